#!/usr/bin/python3
"""Bifurcation diagram of orbitcont branch files: mu (log) against an orbit measure, stable points solid, unstable
dashed, special points marked (fold, branch point, period doubling, Neimark-Sacker).

    examples/plot_branch.py branch.h5 [more.h5 | orbit.h5 | table.txt ...] [-o branch.png] [--measure kappa_rms|kappa_max]
                            [--mu-range LO HI] [--title TEXT]

A segment next to a located special point is drawn as the other end's stability; a switched branch is joined to the
nearest branch point or period doubling of another branch in its file. An orbitfind file (no /branch) is one marker,
filled when its multipliers are all inside the circle. A .txt file is a table of tools/branch_table.py (kappa_rms only): the branches kept in bench/ after their .h5 files
are gone; each '# file' block of it is drawn as its own branches.

Needs Debian's python3-h5py and python3-matplotlib."""
import argparse
import re
import h5py
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

COLS = "branch,period,type,mu,kappa_rms,kappa_max,residual,unstable,stable,newton,ds,test,nmult,legs,turn".split(",")
SPECIAL = {3: ("fold", "o", "tab:red"), 4: ("branch point", "s", "tab:green"), 5: ("period doubling", "D", "tab:purple"),
           6: ("Neimark-Sacker", "^", "tab:orange")}

ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
ap.add_argument("files", nargs="+")
ap.add_argument("-o", default="branch.png")
ap.add_argument("--measure", default="kappa_rms", choices=["kappa_rms", "kappa_max"])
ap.add_argument("--title", help="the figure's title (default: the file names)")
ap.add_argument("--mu-range", nargs=2, type=float, metavar=("LO", "HI"), help="the mu axis from LO to HI")
a = ap.parse_args()

fig, ax = plt.subplots(figsize=(7, 4.5))
seen = set()
# point types by code, as orbitcont writes them (ContinuationPointTypes) and tools/branch_table.py prints them
TYPES = {t: i for i, t in enumerate(["regular", "start", "end", "fold", "branch point", "period doubling", "Neimark-Sacker"])}
ROW = re.compile(r"^\s*(\d+)\s+(\d+)\s+(%s)\s+(\S+)\s+(\S+)\s+(-?\d+)(\s|$)" % "|".join(TYPES))  # unstable -1: not computed


def read_table(path):
    """The columns of a tools/branch_table.py table; branches numbered apart per '# file' block; the unknowns from its
    header (a header that does not name them: curvature)."""
    rows, block, space = [], -1, "curvature"
    for line in open(path):
        if line.startswith("# ") and ": N = " in line:
            block += 1
            if "space = shape" in line:
                space = "shape"
        m = ROW.match(line)
        if m:
            b, per, t, mu, krms, unst = m.groups()[:6]
            rows.append((1000 * max(block, 0) + int(b), int(per), TYPES[t], float(mu), float(krms), int(unst)))
    if not rows:
        raise SystemExit("%s: no rows of tools/branch_table.py found" % path)
    if a.measure != "kappa_rms":
        raise SystemExit("%s: a table has kappa_rms only (--measure kappa_rms)" % path)
    R = np.array(rows, dtype=float)
    return {"branch": R[:, 0], "period": R[:, 1], "type": R[:, 2], "mu": R[:, 3], "kappa_rms": R[:, 4],
            "stable": (R[:, 5] == 0).astype(float)}, space


for path in a.files:
    if path.endswith(".txt"):
        c, space = read_table(path)
    else:
        f = h5py.File(path, "r")
        if "/branch" not in f and "/orbit" in f:   # an orbitfind file: one orbit, a marker (filled when stable)
            at = f["/orbit"].attrs
            K = f["/orbit/curvature"][0]
            yv = np.sqrt(np.mean(K ** 2)) if a.measure == "kappa_rms" else np.abs(K).max()
            sp = at.get("space", b"curvature")
            sp = sp.decode() if isinstance(sp, bytes) else str(sp)
            color = "C%d" % (int(at["periods"]) - 1 + (3 if sp == "shape" else 0))
            M = f["/floquet/multipliers"][...] if "/floquet/multipliers" in f else None
            stable = M is not None and bool(np.all(np.hypot(M[:, 0], M[:, 1]) <= 1))
            ax.plot([at["mu"]], [yv], "o", color=color, ms=5, mfc=color if stable else "none",
                    label=None if "orbitfind orbit" in seen else "orbitfind orbit (filled: stable)")
            seen.add("orbitfind orbit")
            print("%s: one orbit at mu %.6g, %s" % (path, at["mu"], "stable" if stable else "unstable" if M is not None else "no multipliers"))
            continue
        P = f["/branch/points"][...]
        c = {k: P[:, i] for i, k in enumerate(COLS[: P.shape[1]])}  # files of 13 columns have no legs
        space = f["/branch"].attrs.get("space", b"curvature")
        space = space.decode() if isinstance(space, bytes) else str(space)
    for b in np.unique(c["branch"]):
        # the continuation steps in file order, with the located special points between their steps' ends (orbitcont
        # writes a located point before the step's end), so that a change of stability splits its step's segment
        sel = np.where(c["branch"] == b)[0]
        if len(sel) == 0:
            continue
        mu, y, st = c["mu"][sel], c[a.measure][sel], c["stable"][sel]
        per = int(c["period"][sel[0]])
        # shape unknowns (the filament's orbits) apart from curvature ones (the reset map's where the orbits turn)
        color = "C%d" % (per - 1 + (3 if space == "shape" else 0))
        ty = c["type"][sel]
        for i in range(len(sel) - 1):
            # a segment is styled by the stability of its inside: where one end is a located special point (stability
            # changes there), by the other end; between two regular ends, solid only when both are stable
            s0, s1 = st[i], st[i + 1]
            if ty[i] in SPECIAL and ty[i + 1] not in SPECIAL:
                s0 = s1
            elif ty[i + 1] in SPECIAL and ty[i] not in SPECIAL:
                s1 = s0
            ax.plot(mu[i:i + 2], y[i:i + 2], "-" if s0 and s1 else "--", color=color, lw=1.5)
        # a switched branch leaves a branch point or period doubling of another branch of the file (the file does not
        # say which): its first point is joined to the nearest one, in log mu and the measure, when that is close
        bp = np.where(np.isin(c["type"], [4, 5]) & (c["branch"] != b))[0]
        if len(bp) and b > 0:
            lm, ly = np.log(c["mu"][bp]), c[a.measure][bp]
            scale = max(np.ptp(np.log(c["mu"])), 1e-3), max(np.ptp(c[a.measure]), 1e-3)
            d = np.hypot((lm - np.log(mu[0])) / scale[0], (ly - y[0]) / scale[1])
            k = int(np.argmin(d))
            if d[k] < 0.25:
                ax.plot([c["mu"][bp[k]], mu[0]], [ly[k], y[0]], "-" if st[0] else "--", color=color, lw=1.5)
        lab = "period %d, %s unknowns" % (per, space)
        if lab not in seen:
            ax.plot([], [], "-", color=color, label=lab)
            seen.add(lab)
    print("%s: %d points, %d branches, %d special points" % (path, len(c["mu"]), len(np.unique(c["branch"])),
                                                           int(np.isin(c["type"], list(SPECIAL)).sum())))
    for t, (name, mk, col) in SPECIAL.items():
        sel = np.where(c["type"] == t)[0]
        if len(sel):
            ax.plot(c["mu"][sel], c[a.measure][sel], mk, color=col, ms=7, mfc="none", mew=1.5,
                    label=name if name not in seen else None)
            seen.add(name)
ax.plot([], [], "k-", label="stable")
ax.plot([], [], "k--", label="unstable")
if a.mu_range:
    ax.set_xlim(*a.mu_range)
lo, hi = ax.get_xlim()
if lo > 0 and hi / lo > 1.5:   # mu spans decades: log axis; a zoom on one point: linear, with mu relative to its middle
    ax.set_xscale("log")
else:
    ax.ticklabel_format(axis="x", style="sci", scilimits=(0, 0), useOffset=True)
ax.set_xlabel("mu")
ax.set_ylabel({"kappa_rms": "RMS curvature of the orbit (1/L)", "kappa_max": "max |kappa| (1/L)"}[a.measure])
ax.legend(fontsize=8)
ax.set_title(a.title or ", ".join(p.split("/")[-1] for p in a.files), fontsize=8)
fig.tight_layout()
fig.savefig(a.o, dpi=130)
print("wrote", a.o)
