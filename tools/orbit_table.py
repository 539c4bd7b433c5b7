#!/usr/bin/python3
"""One line per orbitfind file: mu, sigma, N, period p, kappa_rms of the first state, the mirror defect of the two
halves of a period-2 orbit (|k(T) + k(0)| / |k(0)|, '-' for other periods), the net rotation over p periods, Newton's
residual, and the leading multipliers (|m| and arg for complex ones) with the count outside the unit circle.
Usage: tools/orbit_table.py orbit.h5 [more.h5] [--nmult 3]"""
import argparse
import h5py, numpy as np

ap = argparse.ArgumentParser(description=__doc__)
ap.add_argument("files", nargs="+")
ap.add_argument("--nmult", type=int, default=3)
a = ap.parse_args()
print("# file mu sigma N p kappa_rms mirror_defect rotation_rad residual unstable leading_multipliers")
for fn in a.files:
    with h5py.File(fn, "r") as f:
        at = dict(f["/orbit"].attrs)
        K = f["/orbit/curvature"][...]
        M = f["/floquet/multipliers"][...] if "/floquet/multipliers" in f else np.zeros((0, 2))
    p = int(at["periods"])
    mirror = "%.4f" % (np.linalg.norm(K[1] + K[0]) / np.linalg.norm(K[0])) if p == 2 and len(K) > 1 else "-"
    out = sum(1 for m in M if np.hypot(*m) > 1)
    ms = []
    for re, im in M[: a.nmult]:
        ms.append("%+.5f" % re if im == 0 else "%+.5f%+.5fi(|m| %.5f, arg %+.4f)" % (re, im, np.hypot(re, im), np.arctan2(im, re)))
    print("%s %.6g %g %d %d %.4f %s %.2e %.2e %s %s" % (fn, at["mu"], at["sigma"], at["N"], p, np.sqrt(np.mean(K[0] ** 2)), mirror,
                                                  at["rotation"], at["residual"], out if len(M) else "-", " ".join(ms) if ms else "-"))
