#!/usr/bin/env python3
"""ns_crossing.py orbits.txt | orbit.h5 ...: where a complex pair of Floquet multipliers crosses the unit circle (a Neimark–Sacker
point) in a bench/orbit_scan.sh table. Per converged row: mu, the complex pair of largest modulus among the three
leading multipliers, its modulus and argument; then every crossing of |m| = 1 between neighbouring rows, interpolated
linearly in |m| and by the parabola through the bracket and the next row, with its bracket. Rows without
multipliers (Newton failed, the job was stopped) are listed and skipped. orbitfind files (/floquet) are rows too."""
import argparse
import math

ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
ap.add_argument("inputs", nargs="+", metavar="orbits.txt|orbit.h5",
                help="bench/orbit_scan.sh tables and/or orbitfind files with /floquet")
opt = ap.parse_args()

rows = []


def add(mu, ms, name):
    pair = [m for m in ms if abs(m.imag) > 0]
    if not pair:
        print(f"{name:>9}  no complex pair among the three leading multipliers")
        return
    m = max(pair, key=abs)
    rows.append((mu, abs(m), math.atan2(abs(m.imag), m.real)))


lines = []
for path in opt.inputs:
    if path.endswith(".h5"):
        import h5py
        with h5py.File(path, "r") as f:
            if "/floquet/multipliers" not in f:
                print(f"{path}  no multipliers")
                continue
            M = f["/floquet/multipliers"][...]
            add(float(f["/orbit"].attrs["mu"]), [complex(r, i) for r, i in M[:3]], path)
    else:
        lines += open(path).readlines()
for line in lines:
    if line.startswith("#") or not line.strip():
        continue
    f = line.split()
    mu = float(f[0])
    if len(f) < 12 or f[5] == "-":
        print(f"{f[0]:>9}  no multipliers ({f[2]})")
        continue
    add(mu, [complex(float(f[5 + 2 * k]), float(f[6 + 2 * k])) for k in range(3)], f[0])
rows.sort()
print("# mu |pair| arg(rad)")
for mu, a, g in rows:
    print(f"{mu:.4e} {a:.5f} {g:.4f}")
for i, ((m0, a0, _), (m1, a1, _)) in enumerate(zip(rows, rows[1:])):
    if (a0 - 1) * (a1 - 1) < 0:
        mc = m0 + (1 - a0) * (m1 - m0) / (a1 - a0)
        q = ""
        j = i + 2 if i + 2 < len(rows) else i - 1   # the third point: the next row, else the one before
        if 0 <= j < len(rows) and len(rows) >= 3:
            xs, ys = [m0, m1, rows[j][0]], [a0, a1, rows[j][1]]
            c = [v - 1 for v in ys]
            # the parabola through the three points, its root inside the bracket (Newton from the linear estimate)
            def p(x):
                return sum(c[k] * math.prod((x - xs[l]) / (xs[k] - xs[l]) for l in range(3) if l != k) for k in range(3))
            x = mc
            for _ in range(50):
                d = (p(x + 1e-6 * x) - p(x - 1e-6 * x)) / (2e-6 * x)
                x -= p(x) / d
            q = f", {x:.4e} (parabola through it and {rows[j][0]:.4e})" if m0 <= x <= m1 else ""
        print(f"crossing |m| = 1 between {m0:.4e} ({a0:.4f}) and {m1:.4e} ({a1:.4f}): {mc:.4e} (linear in |m|){q}")
