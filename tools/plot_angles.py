#!/usr/bin/python3
"""The straight rod's stability against its orientation (issue #7): the largest multiplier |m| against theta, one
line per mu, from `bench/straight_angles.sh multipliers` tables; and, from `... thresholds` tables, the threshold mu
against theta (a second panel).

usage: plot_angles.py -o out.png [--angles a.txt ...] [--thresholds t.txt ...]
"""
import argparse
import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def rows(path):
    out = []
    for line in open(path):
        if line.startswith("#") or not line.strip():
            continue
        out.append(line.split())
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("-o", required=True)
    ap.add_argument("--angles", nargs="*", default=[])
    ap.add_argument("--thresholds", nargs="*", default=[])
    ap.add_argument("--title", default="")
    a = ap.parse_args()
    npan = (1 if a.angles else 0) + (1 if a.thresholds else 0)
    fig, axs = plt.subplots(1, npan, figsize=(6.5 * npan, 4.5), squeeze=False)
    k = 0
    if a.angles:
        ax = axs[0, k]; k += 1
        data = {}
        for p in a.angles:
            for r in rows(p):
                th, mu = float(r[0]), float(r[1])
                m = [complex(float(r[2 + 2 * j]), float(r[3 + 2 * j])) for j in range(3)]
                data.setdefault(mu, []).append((th, max(abs(z) for z in m)))
        for mu in sorted(data):
            v = np.array(sorted(data[mu]))
            gap = np.where(np.diff(v[:, 0]) > 10)[0]  # not sampled in between: no line across
            v = np.insert(v, gap + 1, np.nan, axis=0)
            ax.plot(v[:, 0], v[:, 1], "o-", ms=3, label="mu = %.4g" % mu)
        ax.axhline(1, color="k", lw=0.8)
        ax.axvline(90, color="grey", lw=0.6, ls=":")
        ax.set_xlabel("orientation of the straight rod at the strobe time (degrees from x)")
        ax.set_ylabel("largest Floquet multiplier |m|")
        ax.set_xlim(0, 180)
        ax.legend(fontsize=8)
        ax.set_title(a.title or "straight rod: stability against orientation")
    if a.thresholds:
        ax = axs[0, k]
        for p in a.thresholds:
            hdr = [l for l in open(p) if l.startswith("# N ")]
            lab = hdr[0].split()[2] if hdr else p
            # stable rods (no threshold in range) break the line
            v = np.array([(float(r[0]), float(r[2]) if r[2] != "-" else np.nan) for r in rows(p)])
            gap = np.where(np.diff(v[:, 0]) > 10)[0]  # not sampled in between: no line across
            v = np.insert(v, gap + 1, np.nan, axis=0)
            none = [float(r[0]) for r in rows(p) if r[2] == "-"]
            if np.isfinite(v[:, 1]).any():
                ax.plot(v[:, 0], v[:, 1], "o-", ms=3, label="N = %s: first loss of stability" % lab)
            if none and hdr:  # stable up to the run's upper mu (header "# N n sigma s mu MU0 .. MU1 ...")
                f = hdr[0].split()
                mu1 = float(f[f.index("..") + 1])
                ax.plot(none, [mu1] * len(none), "^", color="grey", ms=4, label="N = %s: stable up to %.3g" % (lab, mu1))
        ax.axvline(90, color="grey", lw=0.6, ls=":")
        ax.set_xlabel("orientation of the straight rod (degrees from x)")
        ax.set_ylabel("threshold mu")
        ax.set_xlim(0, 180)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(a.o, dpi=120)


if __name__ == "__main__":
    main()
