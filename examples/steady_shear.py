#!/usr/bin/python3
"""Steady shear, the comparison with Liu et al. (PNAS 115, 9438, 2018): shapes over time at several mu and the
morphology class of each run (rigid tumbling, C-buckling, S-shape, snaking).

  steady_shear.py start --bin build/orbitevolve --N 64 --angle -3 --amp 1e-3 --modes 1,2,3 -o start.h5
      a start file for orbitevolve -init file:start.h5:0 : straight at --angle degrees from x, bead 0 at the origin,
      plus the perpendicular displacement amp * sum_k sin(k pi s) over --modes (C- and S-seeds both present)
  steady_shear.py plot run_mu*.h5 -o steady_shear.png [--csv table.csv]
      figure (shapes at 8 times for each mu; shortening and peak curvature against mu) and the class table

Classes, from the trajectory: the shortening eps(t) = 1 - |R_N-1 - R_0| / (contour length) and the curvature kappa(s, t);
lobes = runs of one sign of kappa over the beads where |kappa| > 0.25 max |kappa|, counted at the buckling onset
(the first snapshot with eps >= min(5e-3, 0.3 max eps): the shape of the growing mode).
  rigid    max_t eps < 1e-3 (about 30 x eps(0) for the default start): tumbles without buckling
  C        buckles with one lobe at the onset
  S        two lobes at the onset
  snake    three or more lobes at the onset, or a fold tighter than L/20 (max |kappa| L > 20): higher buckling modes
           whose tight bends then travel along the filament (Liu et al.'s snake turns)
The thresholds are heuristics of this script, stated so that the table can be re-derived; the figure shows the
shapes themselves. Needs numpy, h5py, matplotlib (Debian python3-h5py python3-matplotlib).
"""
import argparse, math, os, shutil, subprocess, sys, tempfile
import numpy as np
import h5py


def make_start(a):
    tmp = tempfile.mkdtemp()
    tpl = os.path.join(tmp, "template.h5")
    # a file in orbitevolve's layout: one tiny step of an unforced straight filament
    subprocess.run([a.bin, "-N", str(a.N), "-flow", "none", "-sigma", "1e9", "-periods", "1", "-strobe", "1",
                    "-init_angle", str(a.angle), "-init_perturb", "0", "-quiet", "-o", tpl], check=True)
    N = a.N
    s = np.arange(N) / (N - 1)
    th = math.radians(a.angle)
    w = sum(a.amp * np.sin(k * math.pi * s) for k in a.modes)
    R = np.stack([s * math.cos(th) - w * math.sin(th), s * math.sin(th) + w * math.cos(th)], axis=1)
    shutil.copy(tpl, a.o)
    with h5py.File(a.o, "r+") as f:
        p = f["trajectory/positions"]
        x = p[...]
        x[0] = R
        p[...] = x
        t = f["trajectory/time"]
        tt = t[...]
        tt[0] = 0
        t[...] = tt
    shutil.rmtree(tmp)
    print(f"steady_shear: wrote {a.o}: N = {N}, angle {a.angle} deg, perturbation {a.amp} x modes {a.modes}")


def curvature(R):
    a = 1.0 / (len(R) - 1)
    p, q = R[1:-1] - R[:-2], R[2:] - R[1:-1]
    th = np.arctan2(p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0], (p * q).sum(1))
    return 2 / a * np.tan(th / 2)


def lobes(k, frac=0.25):
    big = np.abs(k) > frac * np.abs(k).max()
    sg = np.sign(k[big])
    return 1 + int(np.count_nonzero(sg[1:] != sg[:-1])) if sg.size else 0


def classify(path):
    f = h5py.File(path, "r")
    g = f["trajectory"]
    R, t = g["positions"][...], g["time"][:, 0]
    mu = float(g.attrs["mu"])
    eps = np.array([1 - np.linalg.norm(r[-1] - r[0]) / np.linalg.norm(np.diff(r, axis=0), axis=1).sum() for r in R])
    K = np.array([curvature(r) for r in R])
    Eb = (K ** 2).sum(1)
    kb = int(np.argmax(Eb))
    kmax = np.abs(K).max()
    ko = int(np.nonzero(eps >= min(5e-3, 0.3 * eps.max()))[0][0])
    nl = lobes(K[ko])
    if eps.max() < 1e-3:
        cls = "rigid"
    elif nl >= 3 or kmax > 20:
        cls = "snake"
    elif nl == 2:
        cls = "S"
    else:
        cls = "C"
    ang = np.degrees(np.arctan2(R[:, -1, 1] - R[:, 0, 1], R[:, -1, 0] - R[:, 0, 0]))
    return dict(path=path, mu=mu, N=int(g.attrs["N"]), t=t, R=R, eps=eps, kmax=kmax, lobes=nl, tonset=t[ko], tmax=t[kb], cls=cls, eps0=eps[0],
                eps_max=eps.max(), angle_end=ang[-1], wall=float(g.attrs["wall_time"]), steps=int(g.attrs["steps"]))


def plot(a):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    runs = sorted((classify(p) for p in a.files), key=lambda r: r["mu"])
    print(f"{'mu':>10} {'class':>6} {'lobes@onset':>11} {'t onset':>7} {'eps(0)':>8} {'max eps':>9} {'growth':>8} {'max|kappa|L':>11} {'t(max E_b)':>10} {'end angle':>9} {'steps':>7} {'wall s':>7}")
    for r in runs:
        print(f"{r['mu']:10.3g} {r['cls']:>6} {r['lobes']:11d} {r['tonset']:7.1f} {r['eps0']:8.1e} {r['eps_max']:9.2e} {r['eps_max'] / r['eps0']:8.3g} {r['kmax']:11.3g} {r['tmax']:10.2f} {r['angle_end']:9.1f} {r['steps']:7d} {r['wall']:7.1f}")
    first = {}
    for r in runs:
        first.setdefault(r["cls"], r["mu"])
    print("first mu of each class: " + ", ".join(f"{c} {first[c]:.3g}" for c in ("rigid", "C", "S", "snake") if c in first))
    if a.csv:
        with open(a.csv, "w") as fo:
            fo.write("mu,class,lobes_at_onset,t_onset,shortening_0,max_shortening,max_kappa_L,t_max_bending,end_angle_deg,steps,wall_s\n")
            for r in runs:
                fo.write(f"{r['mu']:.6g},{r['cls']},{r['lobes']},{r['tonset']:.2f},{r['eps0']:.3e},{r['eps_max']:.4e},{r['kmax']:.4g},{r['tmax']:.3f},{r['angle_end']:.2f},{r['steps']},{r['wall']:.2f}\n")
    nt = 8
    fig = plt.figure(figsize=(2.0 * nt, 1.25 * len(runs) + 3.2))
    gs = fig.add_gridspec(len(runs) + 2, nt, height_ratios=[1] * len(runs) + [0.25, 2.2])
    for i, r in enumerate(runs):
        T = r["t"]
        # times: spread over the deformation episode (eps > 1% of its max) or over the whole run if rigid
        on = np.nonzero(r["eps"] > 0.01 * r["eps"].max())[0] if r["eps_max"] >= 1e-3 else np.arange(len(T))
        idx = np.unique(np.linspace(max(on[0] - 1, 0), min(on[-1] + 1, len(T) - 1), nt).round().astype(int))
        for j, k in enumerate(idx):
            ax = fig.add_subplot(gs[i, j])
            X = r["R"][k] - r["R"][k].mean(0)
            ax.plot(X[:, 0], X[:, 1], "-", lw=1.5, color="C%d" % ("rigid C S snake".split().index(r["cls"])))
            ax.plot(X[0, 0], X[0, 1], "k.", ms=3)
            ax.set_xlim(-0.55, 0.55); ax.set_ylim(-0.55, 0.55); ax.set_aspect("equal"); ax.set_xticks([]); ax.set_yticks([])
            ax.set_title(f"t = {T[k]:.1f}", fontsize=7)
            if j == 0:
                ax.set_ylabel(f"mu {r['mu']:.3g}\n{r['cls']}", fontsize=8)
    ax = fig.add_subplot(gs[-1, : nt // 2])
    mus = [r["mu"] for r in runs]
    ax.loglog(mus, [max(r["eps_max"], 1e-8) for r in runs], "o-")
    ax.axhline(1e-3, color="gray", ls=":")
    ax.set_xlabel("mu = 8 pi eta S L^4 / B"); ax.set_ylabel("max shortening 1 - |R_end - R_0|/contour")
    ax2 = fig.add_subplot(gs[-1, nt // 2:])
    ax2.loglog(mus, [r["kmax"] for r in runs], "s-", color="C3")
    for r in runs:
        ax2.annotate(r["cls"], (r["mu"], r["kmax"]), fontsize=7, xytext=(2, 4), textcoords="offset points")
    ax2.set_xlabel("mu"); ax2.set_ylabel("max |kappa| L")
    fig.suptitle(f"Steady shear u = y x_hat, N = {runs[0]['N']}: filament along the flow, tilted 3 deg into the compressional quadrant (centre of mass at the origin)", fontsize=9)
    fig.tight_layout()
    fig.savefig(a.o, dpi=110)
    print(f"steady_shear: wrote {a.o}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("start")
    s.add_argument("--bin", default="build/orbitevolve")
    s.add_argument("--N", type=int, default=64)
    s.add_argument("--angle", type=float, default=-3.0)
    s.add_argument("--amp", type=float, default=1e-3)
    s.add_argument("--modes", type=lambda x: [int(k) for k in x.split(",")], default=[1, 2, 3])
    s.add_argument("-o", required=True)
    p = sub.add_parser("plot")
    p.add_argument("files", nargs="+")
    p.add_argument("-o", default="steady_shear.png")
    p.add_argument("--csv")
    a = ap.parse_args()
    make_start(a) if a.cmd == "start" else plot(a)


if __name__ == "__main__":
    main()
