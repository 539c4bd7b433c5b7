#!/usr/bin/python3
"""Checks tools/evolve_returns.py on a synthetic orbitevolve file: a 2-cycle k, -k (times a drift 1 + e n) whose
end-to-end vector turns by a fixed angle a period. Expected: ret1 ~ 2, ret2 = the drift's 2e / (1 + e n) at the
window's largest n, the turn per period the set one, to the 3 digits the script prints (1e-2 relative; a wrong lag or
window is off by more); exits 77 without h5py/numpy."""
import argparse, os, subprocess, sys, tempfile
argparse.ArgumentParser(description=__doc__).parse_args()
try:
    import h5py, numpy as np
except ImportError:
    sys.exit(77)
here = os.path.dirname(os.path.abspath(__file__))
script = os.path.join(here, "..", "tools", "evolve_returns.py")
n, N, e, a = 30, 8, 1e-4, -3e-3
k = np.sin(np.linspace(0, 3, N - 2))
K = np.array([(-1) ** i * (1 + e * i) * k for i in range(n + 1)])
R = np.zeros((n + 1, N, 2))
for i in range(n + 1):
    th = 1.0 + a * i
    R[i, :, 0] = np.linspace(0, 1, N) * np.cos(th)
    R[i, :, 1] = np.linspace(0, 1, N) * np.sin(th)
d = tempfile.mkdtemp()
path = os.path.join(d, "p2-m5.5e5.h5")
with h5py.File(path, "w") as f:
    f["/trajectory/curvature"] = K
    f["/trajectory/positions"] = R
    f["/trajectory/time"] = np.arange(n + 1.0)[:, None]
out = subprocess.run([sys.executable, script, "-w", "10", path], capture_output=True, text=True, check=True).stdout
print(out)
row = out.strip().splitlines()[-1].split()
mu, periods, kap, r1l, r1e, r2l, r2e, turn = row[1], int(row[2]), *map(float, row[3:])
want_r2l = max(2 * e / (1 + e * i) for i in range(n - 5, n + 1))
want_r2e = max(2 * e / (1 + e * i) for i in range(n - 10, n - 4))
fails = []
def check(ok, msg):
    print(("ok    " if ok else "FAIL  ") + msg)
    if not ok: fails.append(msg)
check(mu == "5.5e5" and periods == n, "mu from the name (%s) and %d periods" % (mu, periods))
check(abs(r1l - 2) < 1e-3 and abs(r1e - 2) < 1e-3, "lag-1 return of a sign-flipping cycle ~2 (%.4f, %.4f)" % (r1l, r1e))
check(abs(r2l / want_r2l - 1) < 1e-2 and abs(r2e / want_r2e - 1) < 1e-2, "lag-2 return = the drift (%.3e vs %.3e, %.3e vs %.3e; 1e-2: printed to 3 digits)" % (r2l, want_r2l, r2e, want_r2e))
check(abs(turn / a - 1) < 1e-2, "turn per period %.3e = %.3e" % (turn, a))
check(abs(kap - np.sqrt(np.mean(K[-1] ** 2))) < 1e-3 * kap, "kappa_rms of the last state")
sys.exit(1 if fails else 0)
