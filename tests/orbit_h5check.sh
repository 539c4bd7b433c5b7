#!/usr/bin/env bash
# orbit_h5check.sh FILE N P: the orbit file schema of docs/output.md: /orbit/curvature (P x N-2), /orbit/positions
# (P x N x 2), /orbit/residual_history, /floquet/multipliers (k x 2), /floquet/residuals, /floquet/vectors (k x m,
# m = N - 2 in curvature and 2 N - 2 in planar shape unknowns)
# with their attributes; the curvature table agrees with the curvature of the positions; values are finite. In
# curvature space (/floquet map_turn present) the stability's turn over its map equals the orbit's net rotation, two
# integrations apart (the report's period-by-period states and the stability's explicit map), to 1e-6 relative.
# Needs /usr/bin/python3 with h5py and numpy: exits 77 (skipped) without them.
set -u
py=/usr/bin/python3
[ -x $py ] || { echo "orbit_h5check: SKIP: no $py"; exit 77; }
$py -c "import h5py, numpy" 2> /dev/null || { echo "orbit_h5check: SKIP: $py has no h5py/numpy"; exit 77; }
exec $py - "$@" <<'PYEOF'
import sys, h5py, numpy as np
path, N, P = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
fails = []
def check(cond, msg):
    print(("ok    " if cond else "FAIL  ") + msg)
    if not cond: fails.append(msg)
f = h5py.File(path, "r")
def shape(name):
    return f[name].shape if name in f else None
check(shape("/orbit/curvature") == (P, N - 2), "/orbit/curvature shape %s == %s" % (shape("/orbit/curvature"), (P, N - 2)))
check(shape("/orbit/positions") == (P, N, 2), "/orbit/positions shape %s == %s" % (shape("/orbit/positions"), (P, N, 2)))
check("/orbit/residual_history" in f, "/orbit/residual_history present")
m = shape("/floquet/multipliers")
check(m is not None and len(m) == 2 and m[0] >= 1 and m[1] == 2, "/floquet/multipliers shape %s is (k, 2)" % (m,))
k = m[0] if m else 0
check(shape("/floquet/residuals") is not None and shape("/floquet/residuals")[0] == k, "/floquet/residuals has k = %d rows (%s)" % (k, shape("/floquet/residuals")))
space = f["/orbit"].attrs.get("space", b"curvature") if "/orbit" in f else b"curvature"
space = space.decode() if isinstance(space, bytes) else str(space)
mu_n = N - 2 if space == "curvature" else 2 * N - 2  # unknowns: kappa, or beads 1..N-1 relative to bead 0 (planar)
check(shape("/floquet/vectors") == (k, mu_n), "/floquet/vectors shape %s == %s (%s space)" % (shape("/floquet/vectors"), (k, mu_n), space))
oa = f["/orbit"].attrs if "/orbit" in f else {}
for a in ["N", "dim", "mu", "sigma", "K", "d_over_a", "period", "flow", "hydro", "periods", "minimal_period", "space", "status",
          "snes_reason", "residual", "residual_relative", "newton_iterations", "gmres_iterations", "map_evaluations",
          "wall_time", "rotation", "displacement_x", "displacement_y", "integrator", "integrator_rtol", "integrator_atol"]:
    check(a in oa, "/orbit attribute %s" % a)
if "N" in oa: check(int(oa["N"]) == N, "/orbit N = %s" % oa["N"])
if "periods" in oa: check(int(oa["periods"]) == P, "/orbit periods = %s" % oa["periods"])
if "status" in oa: check(oa["status"] in (b"converged", "converged"), "/orbit status = %s" % oa["status"])
if "residual_relative" in oa: check(0 <= oa["residual_relative"] <= 1e-8, "/orbit residual_relative = %.3e <= 1e-8" % oa["residual_relative"])
fa = f["/floquet"].attrs if "/floquet" in f else {}
for a in ["unstable", "method", "derivative_accuracy"]:
    check(a in fa, "/floquet attribute %s" % a)
if m and len(m) >= 2 and "unstable" in fa:
    mult = f["/floquet/multipliers"][()].reshape(k, -1)
    mod = np.hypot(mult[:, 0], mult[:, -1])
    nu = int(fa["neutral"]) if "neutral" in fa else -1  # the rigid rotation's multiplier (shape space), not counted
    cnt = int(np.sum(mod > 1)) - int(nu >= 0 and mod[nu] > 1)
    check(int(fa["unstable"]) == cnt, "/floquet unstable = %s equals the count of |m| > 1 besides the neutral one (%d)" % (fa["unstable"], cnt))
for name in ["/orbit/curvature", "/orbit/positions", "/floquet/multipliers", "/floquet/vectors"]:
    if name in f: check(np.all(np.isfinite(f[name][()])), "%s finite" % name)
if shape("/orbit/curvature") == (P, N - 2) and shape("/orbit/positions") == (P, N, 2):
    R, kap = f["/orbit/positions"][()], f["/orbit/curvature"][()]
    a = 1.0 / (N - 1)
    worst = 0.0
    for r in range(P):
        p, q = R[r, 1:-1] - R[r, :-2], R[r, 2:] - R[r, 1:-1]
        th = np.arctan2(p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0], np.sum(p * q, axis=1))
        worst = max(worst, np.max(np.abs(2 / a * np.tan(th / 2) - kap[r])) / max(1.0, np.max(np.abs(kap[r]))))
    check(worst < 1e-10, "curvature table = curvature of the positions (2/a tan(theta/2)): %.2e relative (tolerance 1e-10)" % worst)
if "map_turn" in fa:
    rot, turn = float(f["/orbit"].attrs["rotation"]), float(fa["map_turn"])
    check(abs(turn - rot) <= 1e-6 * abs(rot) + 1e-10, "/floquet map_turn %.6e = /orbit rotation %.6e (1e-6 relative)" % (turn, rot))
print("orbit_h5check: %s" % ("OK" if not fails else "FAIL (%d)" % len(fails)))
sys.exit(1 if fails else 0)
PYEOF
