#!/usr/bin/env bash
# tracer_check.sh MODE RUN BIN [OPTS]: orbitevolve runs with tracers whose files are then checked with h5py.
#   schema  /tracers datasets, shapes and attributes; the release row lies on the requested circles about the
#           filament's centre of mass; times match the trajectory; probe samples on j T/rate; the probe velocity at the
#           snapshot times equals an independent NumPy evaluation (complex-step forces + the paper's G), rel 1e-9
#   passive the same run without tracer options has no /tracers group, and its /trajectory equals the run with
#           tracers bitwise (tracers are passive and add nothing to the filament's integration)
#   probe   -tracers_probe alone: probe datasets only, no tracer positions
#   restart 2 periods in one go == 1 period + restart (-init file:b.h5) for 1 more: tracers bitwise, probe 1e-12;
#           a restart with other tracer options than the file's fails with the message
#   scene   FILE.opts made tiny: the schema and the scene's values
#   bench   tools/tracers.sh made tiny, 1 job and 2 jobs: the merged tracers of the split run equal the single run's
#           (1e-12: circle radii are computed differently), and examples/tracers.py wrote its four figures
# Every mode works in a fresh folder tracer_<mode>.d. Exit 77 (skipped) if /usr/bin/python3 has no h5py.
set -u
PY=/usr/bin/python3
if ! "$PY" -c 'import h5py, numpy' > /dev/null 2>&1; then
  echo "tracer_check: SKIP: $PY cannot import h5py and numpy"
  exit 77
fi
mode=$1 RUN=$2 BIN=$3; shift 3
dir="$PWD/tracer_$mode.d"
rm -rf "$dir" && mkdir -p "$dir" && cd "$dir" || exit 1

check() {
  "$PY" - "$@" << 'EOF'
import sys, math
import numpy as np, h5py

fails = 0
def ok(cond, msg):
    global fails
    print(("  ok   " if cond else "  FAIL ") + msg)
    if not cond:
        fails += 1

def energy(R, mu, K, d_over_a):
    N = R.shape[0]; a = 1.0 / (N - 1); d = d_over_a * a; B = 1.0 / mu; H = K * B / d**2
    b = R[1:] - R[:-1]
    l = np.sqrt((b * b).sum(1))          # no abs(): complex-step safe
    u = b / l[:, None]
    return B / a * np.sum(1 - (u[1:] * u[:-1]).sum(1)) + H / (2 * a) * np.sum((l - a) ** 2)

def forces(R, mu, K, d_over_a):       # F = -grad H by complex step (exact to rounding)
    F = np.zeros_like(R); h = 1e-30
    for i in range(R.shape[0]):
        for c in range(R.shape[1]):
            Z = R.astype(complex); Z[i, c] += 1j * h
            F[i, c] = -energy(Z, mu, K, d_over_a).imag / h
    return F

def velocity(X, t, R, F, d, sigma, flow):   # paper eq. (Ueuler) with 8 pi eta = 1, mu0 I inside a bead
    U = np.zeros(3)
    if flow == "periodic": U[0] = math.sin(sigma * t) * X[1]
    elif flow == "steady": U[0] = X[1]
    R3 = np.zeros((R.shape[0], 3)); R3[:, :R.shape[1]] = R
    F3 = np.zeros((R.shape[0], 3)); F3[:, :R.shape[1]] = F
    for Ri, Fi in zip(R3, F3):
        r = X - Ri; Rn = np.linalg.norm(r)
        if Rn < d / 2:
            U += 8 / (3 * d) * Fi; continue
        rr = np.outer(r, r) / Rn**2
        U += (np.eye(3) + rr + d**2 / (4 * Rn**2) * (np.eye(3) / 3 - rr)) @ Fi / Rn
    return U

def s(x):
    return x.decode() if isinstance(x, bytes) else str(x)

def check_tracers(path, circles, per, rmin, rmax, start, periods, strobe, probe=None, rate=64):
    f = h5py.File(path, "r")
    tj, g = f["trajectory"], f["tracers"]
    at, ta = tj.attrs, g.attrs
    N, mu, sigma, K, doa, T, flow = int(at["N"]), float(at["mu"]), float(at["sigma"]), float(at["K"]), float(at["d_over_a"]), float(at["period"]), s(at["flow"])
    d = doa / (N - 1)
    n = circles * per
    rows = (periods - start) * strobe + 1
    pos, tt, rad = g["positions"][...], g["time"][...], g["initial_radius"][...]
    ok(pos.shape == (rows, n, 3) and tt.shape == (rows, 1) and rad.shape == (n, 1), f"shapes positions {pos.shape} time {tt.shape} initial_radius {rad.shape}, expected ({rows}, {n}, 3) ({rows}, 1) ({n}, 1)")
    for name, want in (("count", n), ("circles", circles), ("per_circle", per), ("start_period", start), ("released", 1), ("probe_rate", rate)):
        ok(int(ta[name]) == want, f"attribute {name} = {ta[name]}, expected {want}")
    ok(abs(float(ta["release_time"]) - start * T) <= 1e-12 * max(1, start * T), f"release_time {float(ta['release_time'])!r} = start_period T = {start * T!r}")
    ok(np.isfinite(pos).all(), "tracer positions finite")
    ttraj = tj["time"][...]
    ok(np.array_equal(tt[:, 0], ttraj[start * strobe:, 0]), "tracer times = trajectory snapshot times from the release on (bitwise)")
    R = tj["positions"][start * strobe]
    c = R.mean(0)
    r0 = np.hypot(pos[0, :, 0] - c[0], pos[0, :, 1] - c[1])
    want = np.repeat(np.linspace(rmin, rmax, circles) if circles > 1 else np.array([rmin]), per)
    ok(np.abs(r0 - want).max() <= 1e-13 and np.abs(rad[:, 0] - want).max() <= 1e-15, f"release row on circles about the centre of mass: max |r - r_circle| = {np.abs(r0 - want).max():.1e} (tol 1e-13)")
    ok(np.all(pos[:, :, 2] == 0), "planar filament, tracers at z = 0: z stays exactly 0")
    disp = np.abs(pos[-1] - pos[0]).max()
    ok(disp > 0, f"tracers moved: max |X(end) - X(release)| = {disp:.3e}")
    pt, pv = g["probe_time"][...], g["probe_velocity"][...]
    m = periods * rate + 1
    ok(pt.shape == (m, 1) and pv.shape == (m, 3), f"probe shapes {pt.shape} {pv.shape}, expected ({m}, 1) ({m}, 3)")
    ok(np.abs(pt[:, 0] - np.arange(m) * T / rate).max() <= 1e-12 * periods * T, f"probe times j T/{rate}")
    P = np.array([float(ta["probe_x"]), float(ta["probe_y"]), float(ta["probe_z"])])
    if probe is None:
        probe = (0.0, 0.5, 2 * d)
    ok(np.abs(P - np.array(probe)).max() <= 1e-15, f"probe point {P} = {probe}")
    P3 = P
    err, umax = 0.0, 0.0
    for k in range(0, ttraj.shape[0]):    # snapshot k = probe sample k*64/strobe
        j = k * rate // strobe
        Rk = tj["positions"][k]
        Ud = velocity(P3, ttraj[k, 0], Rk, forces(Rk, mu, K, doa), d, sigma, flow)
        err = max(err, np.abs(pv[j] - Ud).max()); umax = max(umax, np.abs(Ud).max())
    ok(err <= 1e-9 * umax, f"probe velocity at the snapshots = independent NumPy sum: max diff {err:.2e}, max |U| {umax:.2e} (rel tol 1e-9)")
    return f

mode = sys.argv[1]
if mode == "schema":
    check_tracers(sys.argv[2], 3, 8, 0.2, 0.6, 1, 2, 4)
elif mode == "passive":
    a, b = h5py.File(sys.argv[2], "r"), h5py.File(sys.argv[3], "r")
    ok("tracers" not in b, "a run without tracer options writes no /tracers group (groups: " + ", ".join(b.keys()) + ")")
    ok("tracers" in a, "the run with tracers has /tracers")
    for name in ("time", "positions", "curvature"):
        ok(np.array_equal(a["trajectory"][name][...], b["trajectory"][name][...]), f"/trajectory/{name} bitwise equal with and without tracers")
    for name in ("steps", "rhs_evaluations"):
        ok(int(a["trajectory"].attrs[name]) == int(b["trajectory"].attrs[name]), f"{name} equal: {int(a['trajectory'].attrs[name])} and {int(b['trajectory'].attrs[name])}")
elif mode == "probe":
    f = h5py.File(sys.argv[2], "r"); g = f["tracers"]
    ok(sorted(g.keys()) == ["probe_time", "probe_velocity"], f"probe only: datasets {sorted(g.keys())}")
    ok(int(g.attrs["count"]) == 0, f"count {int(g.attrs['count'])} = 0")
    ok(g["probe_velocity"].shape == (2 * 64 + 1, 3), f"probe_velocity {g['probe_velocity'].shape}")
    ok(np.isfinite(g["probe_velocity"][...]).all(), "probe velocity finite")
elif mode == "restart":
    a, b, c = (h5py.File(p, "r")["tracers"] for p in sys.argv[2:5])
    m = int(sys.argv[5])
    pa, pc, ta, tc = a["positions"][...], c["positions"][...], a["time"][:, 0], c["time"][:, 0]
    ok(pa.shape[0] == 2 * m + 1 and pc.shape[0] == m + 1, f"tracer rows {pa.shape[0]} and {pc.shape[0]}, expected {2 * m + 1} and {m + 1}")
    ok(np.array_equal(pc[0], b["positions"][-1]), "restart row 0 = last tracer row of the first part, bitwise")
    ok(np.array_equal(tc, ta[m:]), "tracer times of the restart = the uninterrupted run's second period, bitwise")
    d = [float(np.abs(pc[k] - pa[m + k]).max()) for k in range(m + 1)]
    print("  per-row max |c - a|: " + " ".join(f"{x:.1e}" for x in d))
    ok(max(d) == 0, "tracer positions of the restart equal the uninterrupted run bitwise")
    ok(float(c.attrs["release_time"]) == float(a.attrs["release_time"]), f"release_time kept: {float(c.attrs['release_time'])!r}")
    va, vc, qa, qc = a["probe_velocity"][...], c["probe_velocity"][...], a["probe_time"][:, 0], c["probe_time"][:, 0]
    j = int(np.argmin(np.abs(qa - qc[0])))
    n = min(len(qc), len(qa) - j)
    dv = np.abs(vc[:n] - va[j:j + n]).max(); dt = np.abs(qc[:n] - qa[j:j + n]).max()
    ok(n == len(qc) and dt <= 1e-13 * qa[-1] and dv <= 1e-12 * np.abs(va).max(), f"probe samples of the restart = the uninterrupted run's: {n} of {len(qc)} rows, max time diff {dt:.1e}, max velocity diff {dv:.1e} (rel 1e-12)")
elif mode == "bench":
    one = h5py.File(sys.argv[2], "r")["tracers"]
    parts = [h5py.File(p, "r")["tracers"] for p in sys.argv[3:5]]
    X1 = one["positions"][...]
    X2 = np.concatenate([g["positions"][...] for g in parts], axis=1)
    ok(X1.shape == X2.shape, f"merged shape {X2.shape} = single run {X1.shape}")
    if X1.shape == X2.shape:
        dd = np.abs(X1 - X2).max()
        ok(dd <= 1e-12, f"split tracers = single run: max diff {dd:.1e} (tol 1e-12)")
    import os
    for name in ("positions", "msd", "cdf", "probe"):
        f = os.path.join(sys.argv[5], f"tracers_{name}.png")
        ok(os.path.exists(f) and os.path.getsize(f) > 10000, f"figure {f} written")
elif mode == "scene":
    opts, path, over = sys.argv[3], sys.argv[2], sys.argv[4:]
    toks = []
    for line in open(opts):
        toks += line.split("#")[0].split()
    toks += over
    v = {}
    i = 0
    while i < len(toks):
        if i + 1 < len(toks) and not (toks[i + 1].startswith("-") and not toks[i + 1][1:2].isdigit()):
            v[toks[i]] = toks[i + 1]; i += 2
        else:
            v[toks[i]] = "true"; i += 1
    print(f"  options (file, then overrides): {v}")
    f = check_tracers(path, int(v["-tracers_circles"]), int(v["-tracers_per_circle"]), float(v["-tracers_radius_min"]), float(v["-tracers_radius_max"]),
                      int(v["-tracers_start_period"]), int(v["-periods"]), int(v["-strobe"]), rate=int(v.get("-tracers_probe_rate", 64)))
    at = f["trajectory"].attrs
    ok(abs(float(at["mu"]) - float(v["-mu"])) <= 1e-9 * float(v["-mu"]) and abs(float(at["sigma"]) - float(v["-sigma"])) <= 1e-12, f"scene mu {float(at['mu'])} sigma {float(at['sigma'])}")
print("tracer_check: " + ("OK" if not fails else f"{fails} FAILED"))
sys.exit(1 if fails else 0)
EOF
}

base=(-N 16 -mu 3e5 -sigma 1.5 -quiet)
tr=(-tracers_circles 3 -tracers_per_circle 8 -tracers_radius_min 0.2 -tracers_radius_max 0.6)
case $mode in
schema)
  "$RUN" "$BIN" "${base[@]}" "${tr[@]}" -tracers_start_period 1 -periods 2 -strobe 4 -o run.h5 || exit 1
  check schema run.h5
  ;;
passive)
  "$RUN" "$BIN" "${base[@]}" "${tr[@]}" -periods 1 -strobe 4 -o with.h5 || exit 1
  "$RUN" "$BIN" "${base[@]}" -periods 1 -strobe 4 -o without.h5 || exit 1
  check passive with.h5 without.h5
  ;;
probe)
  "$RUN" "$BIN" "${base[@]}" -tracers_probe 0,0.5,0.1 -periods 2 -strobe 2 -o run.h5 || exit 1
  check probe run.h5
  ;;
restart)
  common=("${base[@]}" "${tr[@]}" -strobe 4)
  "$RUN" "$BIN" "${common[@]}" -periods 2 -o a.h5 || exit 1
  "$RUN" "$BIN" "${common[@]}" -periods 1 -o b.h5 || exit 1
  "$RUN" "$BIN" "${common[@]}" -periods 1 -init file:b.h5 -o c.h5 || exit 1
  check restart a.h5 b.h5 c.h5 4 || exit 1
  # other tracer options than the file's: refused with the message, no output
  msg="b.h5 has 24 tracers but this run has -tracers_circles 2 x -tracers_per_circle 8: pass the file's tracer options"
  out=$("$BIN" "${base[@]}" -tracers_circles 2 -tracers_per_circle 8 -strobe 4 -periods 1 -init file:b.h5 -o d.h5 2>&1); rc=$?
  if [ $rc -eq 0 ] || ! grep -qF -- "$msg" <<< "$out" || ls d.h5* > /dev/null 2>&1; then
    echo "$out"; echo "tracer_check: FAIL: a restart with other tracer options must fail with: $msg"; exit 1
  fi
  echo "  ok   restart with other tracer options refused: $msg"
  ;;
bench)
  BENCH=$1
  for j in 1 2; do
    N=12 CIRCLES=4 PER=4 TRANSIENT=1 STROBE=2 BIN="$BIN" EXTRA="-tracers_probe_rate 16" "$BENCH" "out$j" 2 $j || exit 1
  done
  check bench out1/tracers_job0.h5 out2/tracers_job0.h5 out2/tracers_job1.h5 out2
  ;;
scene)
  OPTS=$1; shift
  over=(-N 16 -periods 2 -strobe 2 -tracers_start_period 1 -tracers_circles 2 -tracers_per_circle 4)
  "$RUN" "$BIN" -options_file "$OPTS" "${over[@]}" -quiet -o run.h5 || exit 1
  check scene run.h5 "$OPTS" "${over[@]}"
  ;;
*)
  echo "tracer_check: unknown mode $mode"; exit 2
  ;;
esac
