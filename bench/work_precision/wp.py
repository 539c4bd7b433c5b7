#!/usr/bin/python3
"""Work-precision sweep (issue #6): one forcing period from a perturbed straight and a buckled
start, every integrator the project offers, tolerances 1e-3 .. 1e-10, against a reference from two different
methods at tight tolerance. Usage (from the repository root):

  nice -n 10 bench/work_precision/wp.py --N 64 [--mu 1.7e5,0.84e6,6.7e6] [--sigma 0.75,1.5] [--starts straight,buckled]
      [--methods all|ck5,rodasp,...] [--tols 1e-3,...,1e-10] [--repeats 3] [--budget 200000] [--timeout 900]
      [--build build-wp] [--out bench/results/work_precision/wp-N64.csv]

Every run is `orbitevolve -periods 1` with -integ_ts_rtol tol -integ_ts_atol tol/100 (the project's default ratio),
plus the step budget -integ_ts_max_steps BUDGET: a run that needs more steps stops with the integrator's
diagnosis and is recorded as status "exceeds budget", not waited for; one that runs past --timeout seconds is
recorded as "timeout". Wall time is orbitevolve's own measurement, the file attribute /trajectory wall_time
(integration only: setup, start-file read and output write excluded), the median of --repeats runs (runs slower than --repeat-below seconds are run once).
Error: max_i |R_i(T) - R_i^ref(T)| / L (L = 1) and max_i |kappa_i - kappa_i^ref| (1/L).
Reference: REF_A = rodasp at rtol --ref-rtol (1e-13, atol rtol/100); checked against REF_B = ck5 at rtol 1e-13 where
that is affordable (N <= 64), else against ra34pw2 at rtol --ref-b-rtol (1e-12); the agreement max |R_A - R_B| is the
column ref_agreement (errors below it are not resolved). A run over the step budget records the steps the
integrator's diagnosis says the period needs."""
import argparse, csv, math, os, platform, re, subprocess, sys, tempfile, time
import numpy as np
import h5py

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "tools"))
import starts  # noqa: E402

METHODS = {  # name: (kind, TS options)
    "ck5": ("explicit", ["-integ_ts_type", "rk", "-integ_ts_rk_type", "ck5"]),
    "5dp": ("explicit", ["-integ_ts_type", "rk", "-integ_ts_rk_type", "5dp"]),
    "3bs": ("explicit", ["-integ_ts_type", "rk", "-integ_ts_rk_type", "3bs"]),
    "rodas5p": ("implicit", ["-integ_ts_type", "rodas5p"]),  # the default
    "rodasp": ("implicit", ["-integ_ts_type", "rosw", "-integ_ts_rosw_type", "rodasp"]),
    "ra34pw2": ("implicit", ["-integ_ts_type", "rosw", "-integ_ts_rosw_type", "ra34pw2"]),
    "rodas3": ("implicit", ["-integ_ts_type", "rosw", "-integ_ts_rosw_type", "rodas3"]),
    "arkimex4": ("implicit", ["-integ_ts_type", "arkimex", "-integ_ts_arkimex_type", "4"]),
    "bdf2": ("implicit", ["-integ_ts_type", "bdf", "-integ_ts_bdf_order", "2"]),
    "bdf4": ("implicit", ["-integ_ts_type", "bdf", "-integ_ts_bdf_order", "4"]),
    "8vr": ("explicit", ["-integ_ts_type", "rk", "-integ_ts_rk_type", "8vr"]),  # not in "all"
}
ALL = [m for m in METHODS if m != "8vr"]
PAPER = ["-options_file", "options/paper-cashkarp.opts"]  # ck5, atol 1e-6 paper units, rtol 0, max norm
DONE = re.compile(r"Done: ([\d.]+) s wall, (\d+) steps \((\d+) rejected\), (\d+) RHS, (\d+) Jacobians, (\d+) linear")


def machine():
    cpu = "unknown"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{platform.node()}, {os.cpu_count()} cores (nproc), {cpu}"


def commit():
    r = subprocess.run(["git", "describe", "--always", "--dirty"], capture_output=True, text=True)
    return r.stdout.strip() or "unknown"


class Runner:
    def __init__(self, a):
        self.a, self.exe, self.tmp = a, os.path.join(a.build, "orbitevolve"), tempfile.mkdtemp(prefix="wp-")
        self.k = 0

    def run(self, case, extra, repeats, budget=None):
        """One period; returns a dict with status, median wall, counts and the final R, kappa (or None).
        budget: -integ_ts_max_steps (default --budget; the references run with 1e8)."""
        self.k += 1
        budget = budget or self.a.budget
        out = os.path.join(self.tmp, f"run{self.k}.h5")
        cmd = [self.exe] + case["model"] + ["-periods", "1", "-o", out, "-o_overwrite", "-progress", "0"] + extra + [
            "-integ_ts_max_steps", str(budget)]  # after extra: an options file's own budget must not override it
        walls, m = [], None
        for rep in range(repeats):
            t0 = time.time()
            try:
                r = subprocess.run(cmd, capture_output=True, text=True, timeout=self.a.timeout)
            except subprocess.TimeoutExpired:
                return dict(status=f"timeout (not run to completion in {self.a.timeout:g} s)", cmd=cmd)
            if r.returncode:
                txt = r.stdout + r.stderr
                if "step budget" in txt:
                    need = re.search(r"the interval needs ~([0-9.e+]+) steps", txt)
                    return dict(status=f"exceeds budget ({budget} steps" + (f"; needs ~{float(need.group(1)):.2g} per period)" if need else ")"), cmd=cmd)
                msg = re.search(r"PETSC ERROR: (time integration.*)", txt) or re.search(r"PETSC ERROR: ([A-Za-z].*)", txt)
                return dict(status="failed: " + (msg.group(1)[:200] if msg else f"exit {r.returncode}"), cmd=cmd)
            m = DONE.search(r.stdout)
            with h5py.File(out, "r") as f:  # full precision (stdout rounds to 0.01 s)
                walls.append(float(f["/trajectory"].attrs["wall_time"]))
            if walls[0] > self.a.repeat_below:
                break
        with h5py.File(out, "r") as f:
            R, kap = f["/trajectory/positions"][-1], f["/trajectory/curvature"][-1]
        os.remove(out)
        return dict(status="ok", wall=float(np.median(walls)), repeats=len(walls), steps=int(m.group(2)),
                    rejected=int(m.group(3)), rhs=int(m.group(4)), jac=int(m.group(5)), solves=int(m.group(6)),
                    R=R, kappa=kap, cmd=cmd)


def tol_opts(tol):
    return ["-integ_ts_rtol", f"{tol:g}", "-integ_ts_atol", f"{tol / 100:g}"]


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--N", default="64")
    p.add_argument("--mu", default="1.7e5,0.84e6,6.7e6")
    p.add_argument("--sigma", default="0.75,1.5")
    p.add_argument("--starts", default="straight,buckled")
    p.add_argument("--methods", default="all")
    p.add_argument("--tols", default="1e-3,1e-4,1e-5,1e-6,1e-7,1e-8,1e-9,1e-10")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--repeat-below", type=float, default=2.0, help="repeat only runs faster than this (s)")
    p.add_argument("--budget", type=int, default=200000, help="-integ_ts_max_steps of every run")
    p.add_argument("--timeout", type=float, default=900)
    p.add_argument("--ref-b", default="auto", help="second reference: ck5, ra34pw2 or auto (ck5 if N <= 64)")
    p.add_argument("--ref-rtol", type=float, default=1e-13, help="rtol of the reference rodasp run (atol rtol/100)")
    p.add_argument("--ref-b-rtol", type=float, default=None, help="rtol of the second reference (default 1e-13 for ck5, 1e-12 for ra34pw2)")
    p.add_argument("--build", default="build-wp")
    p.add_argument("--out", default=None)
    p.add_argument("--cases", default="", help="only these start:mu:sigma triples (comma-separated); default all")
    p.add_argument("--skip-cases", default="", help="not these start:mu:sigma triples")
    a = p.parse_args()
    names = ALL if a.methods == "all" else a.methods.split(",")
    tols = [float(t) for t in a.tols.split(",")]
    Ns = [int(x) for x in a.N.split(",")]
    out = a.out or os.path.join(HERE, "..", "results", "work_precision", f"wp-N{'-'.join(map(str, Ns))}.csv")
    info = dict(commit=commit(), machine=machine(), started=time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()))
    print(f"# work-precision: commit {info['commit']}, machine {info['machine']}, {info['started']}", flush=True)
    run = Runner(a)
    fields = ["N", "mu", "sigma", "start", "method", "tol", "status", "wall_s", "repeats", "steps", "rejected", "rhs",
              "jacobians", "linear_solves", "map_error", "kappa_error", "ref_agreement", "ref_b", "commit", "machine"]
    fh = open(out, "w", newline="")
    w = csv.DictWriter(fh, fieldnames=fields)
    w.writeheader()
    t_all = time.time()
    for N in Ns:
        startfile = os.path.join(run.tmp, f"buckled{N}.h5")
        if "buckled" in a.starts:
            starts.make("buckled", N, startfile, a.build)
        for start in a.starts.split(","):
            init = [] if start == "straight" else ["-init", f"file:{startfile}:1"]
            for mu in a.mu.split(","):
                for sigma in a.sigma.split(","):
                    key = f"{start}:{mu}:{sigma}"
                    if (a.cases and key not in a.cases.split(",")) or key in a.skip_cases.split(","):
                        continue
                    case = dict(model=["-N", str(N), "-mu", mu, "-sigma", sigma] + init)
                    tc = time.time()
                    ref = run.run(case, METHODS["rodasp"][1] + tol_opts(a.ref_rtol), 1, budget=100000000)
                    if ref["status"] != "ok":
                        print(f"N={N} mu={mu} sigma={sigma} {start}: reference failed: {ref['status']}", flush=True)
                        continue
                    rb = a.ref_b if a.ref_b != "auto" else ("ck5" if N <= 64 else "ra34pw2")
                    refb = run.run(case, METHODS[rb][1] + tol_opts(a.ref_b_rtol or (1e-13 if rb == "ck5" else 1e-12)), 1, budget=100000000)
                    agree = float(np.abs(refb["R"] - ref["R"]).max()) if refb["status"] == "ok" else float("nan")
                    print(f"N={N} mu={mu} sigma={sigma} start={start}: reference rodasp {a.ref_rtol:g} ({ref['wall']:.1f} s) vs {rb} "
                          f"{a.ref_b_rtol or (1e-13 if rb == 'ck5' else 1e-12):g}: "
                          f"{agree:.2e} ({refb['status']})", flush=True)
                    jobs = [("paper ck5", None, PAPER)] + [(nm, t, METHODS[nm][1] + tol_opts(t)) for nm in names for t in tols]
                    skip = set()
                    for nm, t, extra in jobs:
                        if nm in skip:  # a method that exceeded the budget at a looser tolerance will at tighter ones
                            r = dict(status=f"exceeds budget ({a.budget} steps) at a looser tolerance: not run")
                        else:
                            r = run.run(case, extra, a.repeats)
                        row = dict(N=N, mu=mu, sigma=sigma, start=start, method=nm, tol="" if t is None else f"{t:g}",
                                   status=r["status"], ref_agreement=f"{agree:.3e}", ref_b=rb, **info_row(info))
                        if r["status"] == "ok":
                            row.update(wall_s=f"{r['wall']:.4g}", repeats=r["repeats"], steps=r["steps"], rejected=r["rejected"],
                                       rhs=r["rhs"], jacobians=r["jac"], linear_solves=r["solves"],
                                       map_error=f"{float(np.abs(r['R'] - ref['R']).max()):.4e}",
                                       kappa_error=f"{float(np.abs(r['kappa'] - ref['kappa']).max()):.4e}")
                        elif "budget" in r["status"] and METHODS.get(nm, ("explicit",))[0] == "explicit" and t is not None:
                            skip.add(nm)
                        w.writerow(row)
                        fh.flush()
                        print(f"  {nm:9s} tol {row['tol']:6s} {r['status'][:40]:12s} wall {row.get('wall_s', '-'):>8s} steps "
                              f"{row.get('steps', '-')!s:>7s} RHS {row.get('rhs', '-')!s:>8s} error {row.get('map_error', '-')}", flush=True)
                    print(f"  case time {time.time() - tc:.0f} s", flush=True)
    fh.close()
    print(f"wrote {out}; total {time.time() - t_all:.0f} s", flush=True)


def info_row(info):
    return dict(commit=info["commit"], machine=info["machine"])


if __name__ == "__main__":
    main()
