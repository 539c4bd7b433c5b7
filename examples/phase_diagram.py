#!/usr/bin/python3
"""Figures of orbitsweep results (Debian python3-matplotlib, python3-h5py).

  phase_diagram.py SUMMARY.h5 [MORE.h5 ...] [-o fig3.png]  the phase diagram in the (mu, sigma) plane, paper Fig. 3
                                                        (several summaries: rows of one grid run separately)
  phase_diagram.py --panels DIR [DIR ...] [-o fig2.png]  one column per orbitsweep directory (one point each),
                                                        paper Fig. 2: shapes at the last period ends and kappa(s)
                                                        at period ends (solid) and at 0.7 T after them (dashed)

Markers follow the paper: straight (circle), periodic buckling (down triangle), two-period (square), complex (star),
complex transient (diamond); and multi-period (plus), unsettled (open circle), failed or missing (x). An open
marker is a point whose run is partial (checkpoint of an unfinished run); a dot inside marks swimming."""
import sys, os, glob, argparse
import numpy as np
import h5py
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

STYLE = {  # phase name -> (marker, colour, label)
    "straight": ("o", "tab:blue", "straight"),
    "periodic_buckling": ("v", "tab:green", "periodic buckling"),
    "two_period": ("s", "tab:orange", "two-period"),
    "complex": ("*", "tab:red", "complex"),
    "complex_transient": ("D", "tab:purple", "complex transient"),
    "multi_period": ("P", "tab:brown", "multi-period (3, 4)"),
    "unsettled": ("o", "tab:gray", "unsettled (run longer)"),
    "failed": ("x", "black", "failed / missing"),
}


def s(x):
    return x.decode() if isinstance(x, bytes) else str(x)


def diagram(paths, out):
    """One diagram from one or more summary files (rows of a grid run separately, e.g. at other -integ_ settings)."""
    mu, sigma, phase, status, swim, names_of = [], [], [], [], [], []
    for path in paths:
        g = h5py.File(path, "r")["sweep"]
        a = g.attrs
        names = s(a["phase_names"]).split(",")
        m = g["mu"][()].ravel()
        mu += list(m)
        sigma += list(g["sigma"][()].ravel())
        phase += list(g["phase"][()].ravel().astype(int))
        status += list(g["status"][()].ravel().astype(int))
        swim += list(g["swimming"][()].ravel().astype(bool))
        names_of += [names] * len(m)
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    seen = set()
    for i in range(len(mu)):
        name = "failed" if status[i] == 3 else names_of[i][phase[i]]
        m, c, lab = STYLE[name]
        hollow = status[i] == 1 or name == "unsettled"
        kw = dict(marker=m, s=120 if m == "*" else 70, label=None if lab in seen else lab, zorder=3)
        if m == "x":
            ax.scatter(mu[i], sigma[i], c=c, **kw)
        else:
            ax.scatter(mu[i], sigma[i], facecolors="none" if hollow else c, edgecolors=c, linewidths=1.5, **kw)
        if swim[i]:
            ax.scatter(mu[i], sigma[i], c="k", s=6, marker="o", zorder=4)
        seen.add(lab)
    ax.set_xscale("log")
    ax.set_xlabel(r"$\bar\mu = 8\pi\eta S L^4/B$")
    ax.set_ylabel(r"$\sigma = \omega/S$")
    ax.set_title(f"orbitsweep: N = {int(a['N'])}, K = {float(a['K']):g}, {int(a['periods_requested'])} periods, "
                 f"{len(mu)} points (dot: swimming)", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.tight_layout()
    fig.savefig(out, dpi=130)
    counts = {}
    for i in range(len(mu)):
        name = "missing" if status[i] == 3 else names_of[i][phase[i]]
        counts[name] = counts.get(name, 0) + 1
    print("wrote", out, "phases:", counts)


def panels(dirs, out):
    fig, ax = plt.subplots(2, len(dirs), figsize=(3.4 * len(dirs), 6.4), squeeze=False)
    for c, d in enumerate(dirs):
        pts = sorted(glob.glob(os.path.join(d, "mu*.h5")))
        if not pts:
            ax[0, c].set_title(f"{d}: no point file")
            continue
        f = h5py.File(pts[0], "r")
        g = f["point"]
        a = g.attrs
        m, n = int(a["strobe"]), int(a["periods"])
        pos, kap = g["positions"][()], g["curvature"][()]
        N = pos.shape[1]
        sgrid = np.arange(1, N - 1) / (N - 1)
        summ = os.path.join(d, "summary.h5")
        phase = s(a["phase"]) if "phase" in a else "?"
        if os.path.exists(summ):  # the summary's classification (reclassified with its run's options)
            sg = h5py.File(summ, "r")["sweep"]
            phase = s(sg.attrs["phase_names"]).split(",")[int(sg["phase"][()].ravel()[0])]
        last = list(range(max(1, n - 3), n + 1))
        for k in last:
            r = pos[k]
            ax[0, c].plot(r[:, 0], r[:, 1], lw=1.2, label=f"t = {k}T")
            ax[1, c].plot(sgrid, kap[k * m], lw=1.2, label=f"{k}T")
        j07 = int(round(0.7 * m))
        if m > 1 and j07 > 0:
            for k in last[:-1]:
                ax[1, c].plot(sgrid, kap[k * m + j07], "--", lw=0.9, label=f"{k + j07 / m:g}T")
        ax[0, c].set_aspect("equal", adjustable="datalim")
        ax[0, c].set_title(f"mu = {float(a['mu']):.3g}, sigma = {float(a['sigma']):g}\n{phase} ({s(a['status'])}, {n} periods, N = {N})", fontsize=9)
        ax[0, c].set_xlabel("x / L")
        ax[1, c].set_xlabel("s / L")
        ax[0, c].legend(fontsize=6)
        ax[1, c].legend(fontsize=6, ncol=2)
    ax[0, 0].set_ylabel("y / L")
    ax[1, 0].set_ylabel(r"$\kappa L$")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print("wrote", out)


p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
p.add_argument("inputs", nargs="+", help="summary.h5 files (one diagram), or with --panels orbitsweep directories")
p.add_argument("--panels", action="store_true", help="Fig. 2 style: one column per directory")
p.add_argument("-o", default=None, help="output PNG")
args = p.parse_args()
if args.panels:
    panels(args.inputs, args.o or "fig2.png")
else:
    diagram(args.inputs, args.o or os.path.splitext(args.inputs[0])[0] + ".png")
