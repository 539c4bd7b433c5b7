#!/usr/bin/env bash
# evolve_check.sh MODE ...: orbitevolve driver runs whose output files are then checked with h5py.
#   layout  RUN BIN                 file schema, shapes, attributes, snapshot 0 = initial state, times, curvature
#   restart RUN BIN STROBE [OPTS]   2 periods in one go == 1 period + restart (-init file:b.h5) for 1 more, bitwise
#   nan     ERR BIN                 -init from a file with a NaN in the positions fails with the message
#   scene   RUN BIN FILE.opts [OPTS] a scene file with overrides: the file's values and the overrides are what ran
# RUN is run_checked.sh (fails on unused options), ERR is expect_error.sh. Every mode works in its own fresh folder
# evolve_<mode>_<tag>.d under the current directory. Exit 77 (skipped) if /usr/bin/python3 has no h5py.
set -u
PY=/usr/bin/python3
if ! "$PY" -c 'import h5py, numpy' > /dev/null 2>&1; then
  echo "evolve_check: SKIP: $PY cannot import h5py and numpy"
  exit 77
fi
mode=$1; shift

check() { # the h5py checks: check MODE FILES... (prints every measured number, exits 1 on a failed check)
  "$PY" - "$@" << 'EOF'
import sys, math, glob
import numpy as np, h5py

fails = 0
def ok(cond, msg):
    global fails
    print(("  ok   " if cond else "  FAIL ") + msg)
    if not cond:
        fails += 1

def s(x):
    return x.decode() if isinstance(x, bytes) else str(x)

def initial_state(N, angle_deg, A, mode):
    th = angle_deg * math.pi / 180.0
    i = np.arange(N)
    a = 1.0 / (N - 1)
    sv, w = i * a, A * np.sin(mode * math.pi * i / (N - 1))
    return np.stack([sv * math.cos(th) - w * math.sin(th), sv * math.sin(th) + w * math.cos(th)], axis=1)

def curvature(R, a):
    p, q = R[1:-1] - R[:-2], R[2:] - R[1:-1]
    th = np.arctan2(p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0], (p * q).sum(1))
    return 2 / a * np.tan(th / 2)

def bending(R, mu):
    b = np.diff(R, axis=0)
    u = b / np.linalg.norm(b, axis=1)[:, None]
    a = 1.0 / (len(R) - 1)
    return (1 / mu) / a * np.sum(1 - (u[1:] * u[:-1]).sum(1))

def check_file(path, N, mu, sigma, flow, K, angle, A, mode, periods, strobe):
    """Schema and numbers every orbitevolve file must satisfy; returns the /trajectory group."""
    g = h5py.File(path, "r")["trajectory"]
    at = g.attrs
    ns = periods * strobe + 1
    T = 2 * math.pi / sigma
    t, R, kap = g["time"][...], g["positions"][...], g["curvature"][...]
    ok(t.shape == (ns, 1) and R.shape == (ns, N, 2) and kap.shape == (ns, N - 2),
       f"shapes time {t.shape} positions {R.shape} curvature {kap.shape}, expected ({ns}, 1) ({ns}, {N}, 2) ({ns}, {N - 2})")
    for name, want in (("N", N), ("dim", 2), ("periods", periods), ("strobe", strobe)):
        ok(int(at[name]) == want, f"attribute {name} = {at[name]}, expected {want}")
    for name, want in (("mu", mu), ("sigma", sigma), ("K", K), ("d_over_a", 1.0), ("period", T), ("init_angle_degrees", angle)):
        ok(abs(float(at[name]) - want) <= 1e-12 * abs(want) + 1e-13, f"attribute {name} = {float(at[name])!r}, expected {want!r} (rel tol 1e-12)")
    for name, want in (("flow", flow), ("hydro", "rpy"), ("status", "complete")):
        ok(s(at[name]) == want, f"attribute {name} = '{s(at[name])}', expected '{want}'")
    ok(int(at["steps"]) > 0 and int(at["rhs_evaluations"]) >= int(at["steps"]), f"steps {int(at['steps'])}, rhs evaluations {int(at['rhs_evaluations'])}")
    ok(np.isfinite(R).all() and np.isfinite(kap).all(), "positions and curvature finite")
    if t.shape != (ns, 1) or R.shape != (ns, N, 2):
        return g
    texp = np.array([k * T / strobe for k in range(ns)])
    dt = np.abs(t[:, 0] - texp).max()
    ok(dt <= 1e-14 * periods * T, f"snapshot times k T/strobe: max |t - k T/m| = {dt:.2e} (tol {1e-14 * periods * T:.1e})")
    R0 = initial_state(N, angle, A, mode)
    d0 = np.abs(R[0] - R0).max()
    ok(d0 <= 1e-15, f"snapshot 0 = initial state (angle {angle}, perturbation {A} mode {mode}): max diff {d0:.2e} (tol 1e-15)")
    a = 1.0 / (N - 1)
    dk = max(np.abs(kap[k] - curvature(R[k], a)).max() for k in range(ns))
    kmax = np.abs(kap).max()
    ok(dk <= 1e-9 * max(1.0, kmax), f"curvature = (2/a) tan(theta/2) of the positions: max diff {dk:.2e} (tol {1e-9 * max(1.0, kmax):.1e}, max |kappa| {kmax:.3e})")
    tmp = glob.glob(path + ".tmp.*")
    ok(not tmp, f"no temporary files left ({len(tmp)})")
    return g

mode = sys.argv[1]
if mode == "layout":
    check_file(sys.argv[2], N=12, mu=1e5, sigma=0.75, flow="periodic", K=16, angle=90, A=1e-3, mode=2, periods=2, strobe=3)

elif mode == "restart":
    a, b, c = (h5py.File(p, "r")["trajectory"] for p in sys.argv[2:5])
    m = int(sys.argv[5])
    pa, pb, pc = a["positions"][...], b["positions"][...], c["positions"][...]
    ta, tb, tc = a["time"][...], b["time"][...], c["time"][...]
    ok(pa.shape[0] == 2 * m + 1 and pb.shape[0] == m + 1 and pc.shape[0] == m + 1, f"snapshot counts {pa.shape[0]} {pb.shape[0]} {pc.shape[0]}, expected {2 * m + 1} {m + 1} {m + 1}")
    ok(np.array_equal(pc[0], pb[-1]) and tc[0, 0] == tb[-1, 0], f"restart snapshot 0 = last snapshot of b, bitwise (t = {tc[0, 0]!r} vs {tb[-1, 0]!r})")
    dpos = [float(np.abs(pc[k] - pa[m + k]).max()) for k in range(m + 1)]
    tdiff = [k for k in range(m + 1) if tc[k, 0] != ta[m + k, 0]]
    print("  per-snapshot max |c - a| over the second period: " + " ".join(f"{x:.1e}" for x in dpos))
    print(f"  snapshot times that differ in any bit: {len(tdiff)} of {m + 1}" + (f" (e.g. k = {tdiff[0]}: {tc[tdiff[0], 0]!r} vs {ta[m + tdiff[0], 0]!r})" if tdiff else ""))
    ok(np.array_equal(pc[-1], pa[-1]) and tc[-1, 0] == ta[-1, 0], f"last snapshot of the restart equals the uninterrupted run bitwise: max diff {dpos[-1]:.2e}, t {tc[-1, 0]!r} vs {ta[-1, 0]!r}")
    ok(max(dpos) == 0 and not tdiff, "every snapshot of the second period bitwise equal (positions and times)")

elif mode == "scene":
    opts, path, over = sys.argv[3], sys.argv[2], sys.argv[4:]
    toks = []
    for line in open(opts):
        line = line.split("#")[0].split()
        toks += line
    toks += over  # later options override the file's, as in PETSc
    v = {}
    i = 0
    while i < len(toks):
        if i + 1 < len(toks) and not (toks[i + 1].startswith("-") and not toks[i + 1][1:2].isdigit()):
            v[toks[i]] = toks[i + 1]; i += 2
        else:
            v[toks[i]] = "true"; i += 1
    print(f"  options (file, then overrides): {v}")
    g = check_file(path, N=int(v.get("-N", 256)), mu=float(v.get("-mu", 0.84e6)), sigma=float(v.get("-sigma", 0.75)),
                   flow=v.get("-flow", "periodic"), K=float(v.get("-K", 16)), angle=float(v.get("-init_angle", 90)),
                   A=float(v.get("-init_perturb", 1e-3)), mode=int(v.get("-init_perturb_mode", 2)),
                   periods=int(v.get("-periods", 1)), strobe=int(v.get("-strobe", 1)))
    desc = s(g.attrs["integrator"])
    ts_type = v.get("-integ_ts_type", "rodas5p")  # the default; rosw means rodasp unless its type is given
    want = ts_type + ({"rk": " " + v.get("-integ_ts_rk_type", ""), "rosw": " " + v.get("-integ_ts_rosw_type", "rodasp")}.get(ts_type, ""))
    ok(desc.startswith(want), f"integrator '{desc}' starts with '{want}'")
    if "-integ_ts_atol" in v:
        ok(f"atol {float(v['-integ_ts_atol']):g}" in desc and f"rtol {float(v['-integ_ts_rtol']):g}" in desc, f"integrator tolerances as in the file: '{desc}'")
    if v.get("-flow") == "none":  # pure relaxation: the bending energy can only decrease
        mu = float(v.get("-mu", 0.84e6))
        E = [bending(R, mu) for R in g["positions"][...]]
        ok(all(E[k + 1] < E[k] for k in range(len(E) - 1)), "relaxation: bending energy decreases at every snapshot: " + " ".join(f"{e:.6e}" for e in E))
else:
    print("unknown check", mode); sys.exit(2)
print("evolve_check: " + ("OK" if not fails else f"{fails} FAILED"))
sys.exit(1 if fails else 0)
EOF
}

fresh() { # fresh folder named after the mode and a tag
  dir="$PWD/evolve_${mode}_$1.d"
  rm -rf "$dir" && mkdir -p "$dir" && cd "$dir" || exit 1
}

case $mode in
layout)
  RUN=$1 BIN=$2
  fresh run
  "$RUN" "$BIN" -N 12 -mu 1e5 -sigma 0.75 -periods 2 -strobe 3 -o run.h5 || exit 1
  check layout run.h5
  ;;
restart)
  RUN=$1 BIN=$2 STROBE=$3; shift 3
  fresh "strobe$STROBE"
  common=(-N 12 -mu 1e5 -strobe "$STROBE" -quiet "$@")
  "$RUN" "$BIN" "${common[@]}" -periods 2 -o a.h5 || exit 1
  "$RUN" "$BIN" "${common[@]}" -periods 1 -o b.h5 || exit 1
  "$RUN" "$BIN" "${common[@]}" -periods 1 -init file:b.h5 -o c.h5 || exit 1
  check restart a.h5 b.h5 c.h5 "$STROBE"
  ;;
nan)
  ERR=$1 BIN=$2
  fresh file
  "$BIN" -N 8 -mu 1e5 -periods 1 -strobe 4 -quiet -o good.h5 || exit 1
  "$PY" - << 'EOF' || exit 1
import h5py, numpy as np, shutil
print("evolve_check: writing nan.h5")
shutil.copy("good.h5", "nan.h5")
with h5py.File("nan.h5", "r+") as f:
    p = f["trajectory/positions"]
    x = p[...]
    x[2, 3, 0] = np.nan
    p[...] = x
print("evolve_check: wrote nan.h5 with a NaN in snapshot 2")
EOF
  # the NaN row itself is refused; other rows of the same file are still usable
  "$ERR" "nan.h5: row 2 of /trajectory/positions contains NaN or Inf" "$BIN" -N 8 -mu 1e5 -init file:nan.h5:2 -o out.h5 || exit 1
  "$ERR" "nan.h5: row 2 of /trajectory/positions contains NaN or Inf" "$BIN" -N 8 -mu 1e5 -init file:nan.h5:-3 -o out.h5 || exit 1
  "$BIN" -N 8 -mu 1e5 -init file:nan.h5:1 -quiet -o out.h5 || { echo "evolve_check: FAIL: a finite row of nan.h5 was refused"; exit 1; }
  echo "evolve_check: OK"
  ;;
scene)
  RUN=$1 BIN=$2 OPTS=$3; shift 3
  fresh "$(basename "$OPTS" .opts)"
  "$RUN" "$BIN" -options_file "$OPTS" "$@" -quiet -o run.h5 || exit 1
  check scene run.h5 "$OPTS" "$@"
  ;;
*)
  echo "evolve_check: unknown mode $mode"; exit 2
  ;;
esac
