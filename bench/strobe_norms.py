#!/usr/bin/python3
"""strobe_norms.py FILE [--strobe m] [--periods a:b]: the stroboscopic curvature of a run, as the phase classifier
sees it (src/phase.c): per period k, |kappa| = (int kappa^2 ds)^(1/2) at its end and its largest over the period's
m + 1 snapshots (the scale s), and the lag-1 return error |kappa(kT) - kappa((k-1)T)| / max(s, 0.1); the last column
is the same difference over max(|kappa(kT)|, 0.1), the end-of-period scale, for comparison. Reads an
orbitevolve file (/trajectory/curvature) or an orbitsweep point file (/point/curvature); m defaults to the file's
strobe (orbitsweep) or must be given (orbitevolve -strobe m)."""
import argparse
import h5py
import numpy as np

p = argparse.ArgumentParser()
p.add_argument("file")
p.add_argument("--strobe", type=int, default=None)
p.add_argument("--periods", default=None, help="a:b, periods a..b (default all)")
p.add_argument("--floor", type=float, default=0.1, help="-phase_straight_tol (the scale's floor)")
a = p.parse_args()
f = h5py.File(a.file, "r")
g = f["point"] if "point" in f else f["trajectory"]
k = g["curvature"][()]
m = a.strobe or int(np.ravel(g.attrs.get("strobe", [0]))[0])
if m < 1:
    raise SystemExit("strobe_norms: give --strobe (snapshots per period)")
nc = k.shape[1]
nrm = np.sqrt((k ** 2).sum(1) / (nc + 1))
n = (len(nrm) - 1) // m
lo, hi = (1, n) if a.periods is None else map(int, a.periods.split(":"))
print(f"# {a.file}: {n} periods x {m} snapshots, {nc} curvature values")
print("period  |kappa| end  max over period  lag-1 error (period scale)  (own-norm scale)")
for K in range(max(lo, 1), min(hi, n) + 1):
    s = max(nrm[(K - 1) * m:K * m + 1].max(), a.floor)
    d = np.sqrt(((k[K * m] - k[(K - 1) * m]) ** 2).sum() / (nc + 1))
    print(f"{K:6d}  {nrm[K * m]:11.3e}  {s:15.3e}  {d / s:26.3e}  {d / max(nrm[K * m], a.floor):.3e}")
