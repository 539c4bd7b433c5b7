#!/usr/bin/env python3
"""ns_crossing.py orbits.txt: where a complex pair of Floquet multipliers crosses the unit circle (a Neimark–Sacker
point) in a bench/orbit_scan.sh table. Per converged row: mu, the complex pair of largest modulus among the three
leading multipliers, its modulus and argument; then every crossing of |m| = 1 between neighbouring rows, interpolated
linearly in |m|, with its bracket. Rows without multipliers (Newton failed, the job was stopped) are listed and skipped."""
import math
import sys

rows = []
for line in open(sys.argv[1]):
    if line.startswith("#") or not line.strip():
        continue
    f = line.split()
    mu = float(f[0])
    if len(f) < 12 or f[5] == "-":
        print(f"{f[0]:>9}  no multipliers ({f[2]})")
        continue
    ms = [complex(float(f[5 + 2 * k]), float(f[6 + 2 * k])) for k in range(3)]
    pair = [m for m in ms if abs(m.imag) > 0]
    if not pair:
        print(f"{f[0]:>9}  no complex pair among the three leading multipliers")
        continue
    m = max(pair, key=abs)
    rows.append((mu, abs(m), math.atan2(abs(m.imag), m.real)))
rows.sort()
print("# mu |pair| arg(rad)")
for mu, a, g in rows:
    print(f"{mu:.4e} {a:.5f} {g:.4f}")
for (m0, a0, _), (m1, a1, _) in zip(rows, rows[1:]):
    if (a0 - 1) * (a1 - 1) < 0:
        mc = m0 + (1 - a0) * (m1 - m0) / (a1 - a0)
        print(f"crossing |m| = 1 between {m0:.4e} ({a0:.4f}) and {m1:.4e} ({a1:.4f}): {mc:.4e} (linear in |m|)")
