#!/usr/bin/python3
"""One line per point of orbitcont branch files: branch, period, type, mu, kappa_rms, unstable count and the leading
multipliers (with modulus and argument of complex ones). Usage: tools/branch_table.py branch.h5 [more.h5] [--nmult 4]"""
import argparse
import h5py
import numpy as np

TYPES = ["regular", "start", "end", "fold", "branch point", "period doubling", "Neimark-Sacker"]
ap = argparse.ArgumentParser(description=__doc__)
ap.add_argument("files", nargs="+")
ap.add_argument("--nmult", type=int, default=4)
a = ap.parse_args()
for fn in a.files:
    f = h5py.File(fn, "r")
    P, M = f["/branch/points"][...], f["/branch/multipliers"][...]
    sp = f["/branch"].attrs.get("space", b"curvature")
    sp = sp.decode() if isinstance(sp, bytes) else str(sp)
    print(f"# {fn}: N = {f['/branch'].attrs['N']}, sigma = {f['/branch'].attrs['sigma']}, space = {sp}, {len(P)} points")
    print("# branch period type            mu            kappa_rms   unstable  leading multipliers")
    for r, m in zip(P, M):
        mm = m.reshape(-1, 2)[: min(int(r[12]), a.nmult)]
        ms = "  ".join(f"{x:+.5f}" if y == 0 else f"{x:+.5f}{y:+.5f}i (|m| {abs(complex(x, y)):.5f}, arg {np.angle(complex(x, y)):+.4f})" for x, y in mm)
        print(f"  {int(r[0]):6d} {int(r[1]):6d} {TYPES[int(r[2])]:15s} {r[3]:.6e}  {r[4]:.4e}  {int(r[7]):8d}  {ms}")
