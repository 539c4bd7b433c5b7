#!/usr/bin/python3
"""Where a buckled branch meets the straight one, from a tools/branch_table.py table (issue #7): (1) the straight
orbit's leading real multiplier crossing +1, by linear interpolation between the two straight points (kappa_rms <
--straight_tol) that bracket it, with extra straight points from elsewhere given as --straight mu:multiplier; (2) the
buckled branch's square-root law kappa_rms^2 = c (mu - mu_c) through its two points of smallest kappa_rms; (3) at the
buckled point nearest mu_c, its 1 - m against the straight orbit's slope s = dm/dmu at the crossing: a pitchfork's
exchange of stability predicts 1 - m = 2 s (mu - mu_c), a transcritical one s (mu - mu_c).
Usage: bench/branch_onset.py bench/results/diagram/cont-n256-buckled.txt [--straight 3.0e5:0.894093 --straight 3.15e5:1.118555]"""
import argparse
import re

ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
ap.add_argument("table")
ap.add_argument("--straight", action="append", default=[], help="mu:multiplier of a straight orbit computed elsewhere")
ap.add_argument("--straight_tol", type=float, default=1e-3)
a = ap.parse_args()

row = re.compile(r"^\s*\d+\s+\d+\s+[a-zA-Z\- ]+?\s+([0-9.eE+-]+)\s+([0-9.eE+-]+)\s+\d+\s+([+-][0-9.]+)")
pts = set()
for line in open(a.table):
    m = row.match(line)
    if m: pts.add((float(m.group(1)), float(m.group(2)), float(m.group(3))))
straight = sorted({(mu, m) for mu, k, m in pts if k < a.straight_tol} | {tuple(map(float, s.split(":"))) for s in a.straight})
buckled = sorted((k, mu, m) for mu, k, m in pts if k >= a.straight_tol)
cross = [(p, q) for p, q in zip(straight, straight[1:]) if (p[1] - 1) * (q[1] - 1) <= 0]
assert cross, f"no pair of straight points brackets +1: {straight}"
(m0, v0), (m1, v1) = cross[0]
slope = (v1 - v0) / (m1 - m0)
mu_x = m0 + (1 - v0) / slope
print(f"straight orbit: multiplier {v0:.6f} at {m0:.6g}, {v1:.6f} at {m1:.6g}: crosses +1 at mu = {mu_x:.5g} (slope {slope:.4g} per unit mu)")
(k0, b0, _), (k1, b1, _) = buckled[:2]
c = (k1 ** 2 - k0 ** 2) / (b1 - b0)
mu_c = b0 - k0 ** 2 / c
print(f"buckled branch: kappa_rms {k0:.4g} at {b0:.6g}, {k1:.4g} at {b1:.6g}: kappa_rms^2 = {c:.4g} (mu - mu_c), mu_c = {mu_c:.5g}")
kb, mb, vb = buckled[0]
print(f"nearest buckled point {mb:.6g}: 1 - m = {1 - vb:.4f}; straight slope x (mu - mu_c) = {slope * (mb - mu_x):.4f} "
      f"(pitchfork 2x: {2 * slope * (mb - mu_x):.4f}; with the buckled branch's mu_c: {slope * (mb - mu_c):.4f}, {2 * slope * (mb - mu_c):.4f})")
