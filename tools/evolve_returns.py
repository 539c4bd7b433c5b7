#!/usr/bin/python3
"""evolve_returns.py RUN.h5...: how periodic the late stroboscopic states of orbitevolve runs are (issue #7: does a
period-2 orbit, evolved at a lower mu, stay period-2 or go to a torus?).

Needs one snapshot a period (-strobe 1). Per file, over the last W periods (default 10, -w):
  |kappa|_2 of the last state (1/L, the curvature row's 2-norm scaled as the phase classifier's: sqrt(mean k^2)),
  the largest return errors at lag 1 and 2, |k(n) - k(n - lag)| / |k(n)|, over the window and its first half
  (a decaying error is an orbit being approached, a steady one a torus or a drift),
  and the end-to-end vector's turn per period over the window (rad; an orbit of the filament does not turn).
Prints one row per file, with mu read from the file name's "m<mu>" part when there is one.
"""
import argparse, re

ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
ap.add_argument("-w", type=int, default=10, help="window: the last W periods (default 10)")
ap.add_argument("files", nargs="+", metavar="RUN.h5", help="orbitevolve files with one snapshot a period")
opt = ap.parse_args()
W, args = opt.w, opt.files
import h5py, numpy as np

print("# file mu periods kappa_rms ret1_late ret1_early ret2_late ret2_early turn_per_period_rad")
for path in args:
    with h5py.File(path, "r") as f:
        K = f["/trajectory/curvature"][...]
        R = f["/trajectory/positions"][...]
    n = len(K) - 1
    m = re.search(r"m([0-9.]+e[0-9]+)", path)
    mu = m.group(1) if m else "-"
    if n < W + 2:
        print("%s %s %d too_short" % (path, mu, n))
        continue
    def ret(lag, lo, hi):
        return max(np.linalg.norm(K[i] - K[i - lag]) / np.linalg.norm(K[i]) for i in range(lo, hi + 1))
    mid = n - W // 2
    e = R[:, -1, :] - R[:, 0, :]
    ang = np.unwrap(np.arctan2(e[:, 1], e[:, 0]))
    print("%s %s %d %.4g %.2e %.2e %.2e %.2e %+.2e" % (path, mu, n, np.sqrt(np.mean(K[-1] ** 2)), ret(1, mid, n), ret(1, n - W, mid),
                                                  ret(2, mid, n), ret(2, n - W, mid), (ang[-1] - ang[-1 - W]) / W))
