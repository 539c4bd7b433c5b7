#!/usr/bin/python3
"""One forcing period from the default start: wall time, steps, RHS evaluations and map error against a tight
reference, for the default integrator and the paper's Cash-Karp. Usage:
  bench/period.py [--N 64,128,256] [--mu 0.84e6] [--sigma 0.75] [--build build] [--out bench/results/integrators/period.csv]
The reference is TSROSW rodasp at rtol 1e-13 in lab axes (-integ_frame lab), checked against Cash-Karp at rtol 1e-13 where that is affordable
(N <= 64) and against rodas5p at rtol 1e-13 above; the error is max_i |R_i(T) - R_i^ref(T)| / L and max |kappa - kappa^ref|."""
import argparse, csv, os, re, subprocess, sys, tempfile, time
import h5py, numpy as np

p = argparse.ArgumentParser()
p.add_argument("--N", default="64,128,256")
p.add_argument("--mu", default="0.84e6")
p.add_argument("--sigma", default="0.75")
p.add_argument("--build", default="build")
p.add_argument("--out", default="bench/results/integrators/period.csv")
p.add_argument("--repeats", type=int, default=1)
p.add_argument("--skip-ck-above", type=int, default=1000, help="skip Cash-Karp for N above this")
p.add_argument("--methods", default=".", help="regular expression: run only the methods whose name matches")
a = p.parse_args()
exe = os.path.join(a.build, "orbitevolve")
tmp = tempfile.mkdtemp()

ROSW = ["-integ_ts_type", "rosw"]  # TSROSW; orbitfind makes rodasp its default subtype
LAB = ["-integ_frame", "lab"]  # the references integrate in lab axes: a path independent of the default's frame
METHODS = [
    ("default rodas5p", []),
    ("rodas5p lab", LAB),  # lab axes: the default in 3-D, other flows and on the GPU
    ("rodas5p rtol1e-12 atol1e-9", ["-integ_ts_rtol", "1e-12", "-integ_ts_atol", "1e-9"]),
    ("rodas5p rtol1e-10 atol1e-12", ["-integ_ts_rtol", "1e-10", "-integ_ts_atol", "1e-12"]),
    ("rodas5p rtol1e-9", ["-integ_ts_rtol", "1e-9", "-integ_ts_atol", "1e-11"]),
    ("rodas5p rtol1e-11", ["-integ_ts_rtol", "1e-11", "-integ_ts_atol", "1e-13"]),
    ("rodas5p rtol1e-12", ["-integ_ts_rtol", "1e-12", "-integ_ts_atol", "1e-14"]),
    ("rodasp rtol1e-8", ROSW + ["-integ_ts_rtol", "1e-8", "-integ_ts_atol", "1e-10"]),
    ("rodasp rtol1e-10", ROSW + ["-integ_ts_rtol", "1e-10", "-integ_ts_atol", "1e-12"]),
    ("rodasp rtol1e-12", ROSW + ["-integ_ts_rtol", "1e-12", "-integ_ts_atol", "1e-14"]),
    ("ra34pw2 rtol1e-10", ROSW + ["-integ_ts_rosw_type", "ra34pw2", "-integ_ts_rtol", "1e-10", "-integ_ts_atol", "1e-12"]),
    ("paper cashkarp", ["-options_file", "options/paper-cashkarp.opts"]),
]

def run(N, name, extra):
    out = os.path.join(tmp, f"{N}-{re.sub('[^a-z0-9]', '_', name)}.h5")
    cmd = [exe, "-N", str(N), "-mu", a.mu, "-sigma", a.sigma, "-periods", "1", "-o", out, "-o_overwrite",
           "-progress", "0"] + extra
    walls = []
    for _ in range(a.repeats):
        t0 = time.time()
        r = subprocess.run(cmd, capture_output=True, text=True)
        walls.append(time.time() - t0)
        if r.returncode:
            sys.exit(f"failed: {' '.join(cmd)}\n{r.stdout}\n{r.stderr}")
    m = re.search(r"Done: ([\d.]+) s wall, (\d+) steps \((\d+) rejected\), (\d+) RHS, (\d+) Jacobians, (\d+) linear", r.stdout)
    f = h5py.File(out, "r")
    return dict(wall=float(np.median([float(m.group(1))] if a.repeats == 1 else walls)), steps=int(m.group(2)),
                rejected=int(m.group(3)), rhs=int(m.group(4)), jac=int(m.group(5)), solves=int(m.group(6)),
                R=f["/trajectory/positions"][-1], kappa=f["/trajectory/curvature"][-1])

rows = []
for N in [int(x) for x in a.N.split(",")]:
    ref = run(N, "reference rodasp 1e-13", LAB + ROSW + ["-integ_ts_rtol", "1e-13", "-integ_ts_atol", "1e-15"])
    check = None
    if N <= 64:
        ck = run(N, "reference ck5 1e-13", LAB + ["-integ_ts_type", "rk", "-integ_ts_rk_type", "ck5", "-integ_ts_rtol", "1e-13", "-integ_ts_atol", "1e-15"])
        check = float(np.abs(ck["R"] - ref["R"]).max())
        print(f"N={N}: references rodasp 1e-13 vs ck5 1e-13 agree to {check:.2e}", flush=True)
    else:
        r5 = run(N, "reference rodas5p 1e-13", LAB + ["-integ_ts_type", "rodas5p", "-integ_ts_rtol", "1e-13", "-integ_ts_atol", "1e-15"])
        check = float(np.abs(r5["R"] - ref["R"]).max())
        print(f"N={N}: references rodasp 1e-13 vs rodas5p 1e-13 agree to {check:.2e}", flush=True)
    for name, extra in METHODS:
        if ("cashkarp" in name and N > a.skip_ck_above) or not re.search(a.methods, name):
            continue
        r = run(N, name, extra)
        err = float(np.abs(r["R"] - ref["R"]).max())
        kerr = float(np.abs(r["kappa"] - ref["kappa"]).max())
        row = dict(N=N, mu=a.mu, sigma=a.sigma, method=name, wall_s=r["wall"], steps=r["steps"], rejected=r["rejected"],
                   rhs=r["rhs"], jacobians=r["jac"], linear_solves=r["solves"], map_error=err, kappa_error=kerr,
                   ref_check=check if check is not None else "")
        rows.append(row)
        print(f"N={N:4d} {name:26s} wall {r['wall']:9.2f} s steps {r['steps']:8d} RHS {r['rhs']:9d} error {err:.2e} kappa {kerr:.2e}", flush=True)
with open(a.out, "w", newline="") as fh:
    w = csv.DictWriter(fh, fieldnames=list(rows[0].keys()))
    w.writeheader()
    w.writerows(rows)
print("wrote", a.out)
