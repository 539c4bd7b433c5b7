#!/usr/bin/python3
"""Passive tracers (paper Sec. III D, Fig. mixing) from orbitevolve files with /tracers:

  tracers.py run.h5 [more.h5 ...] --outdir DIR [--late Q0]

Several files of the same filament run with different tracer circles (tools/tracers.sh JOBS > 1) are merged:
their /trajectory must be identical. Writes four PNG figures and prints the numbers behind them:
  tracers_positions.png  tracers at the release (q = 0), after 8 cycles and at the end, coloured by the radius of
                         their initial circle, with the filament
  tracers_msd.png        <rho^2(q)> = mean_k |X_k(qT) - X_k(0)|^2 against q (log-log), slopes 1 and 2 for reference;
                         the fitted exponent over q >= 2
  tracers_cdf.png        rank-order CDF 1 - Q(ds) of the in-plane per-cycle displacement
                         ds = |(X, Y)_k((j+1)T) - (X, Y)_k(jT)| over all cycles j and tracers k; the tail exponent
                         fitted over the largest 10% .. 0.1% of the samples (the paper finds ~ -3); with tracers
                         off the filament's plane (-tracers_z) also the CDF of the out-of-plane |Delta z|
  tracers_probe.png      velocity phase portrait at the probe point (U_x, U_y) and (U_x, U_z), cycles >= Q0
                         (default: the second half of the run), and the disturbance U - U0
Cycles count from the release (t = 0 there, as in the paper). Needs numpy, h5py, matplotlib.
"""
import argparse, math, os, sys
import numpy as np
import h5py


def load(paths):
    fs = [h5py.File(p, "r") for p in paths]
    tj = fs[0]["trajectory"]
    for f, p in zip(fs[1:], paths[1:]):
        if not np.array_equal(f["trajectory/positions"][...], tj["positions"][...]):
            sys.exit(f"tracers.py: {p} has another filament trajectory than {paths[0]}: cannot merge")
    g = [f["tracers"] for f in fs]
    for x, p in zip(g, paths):
        if "positions" not in x:
            sys.exit(f"tracers.py: {p} has no /tracers/positions (probe only, or not released yet)")
    X = np.concatenate([x["positions"][...] for x in g], axis=1)
    rad = np.concatenate([x["initial_radius"][:, 0] for x in g])
    return dict(X=X, t=g[0]["time"][:, 0], rad=rad, tj=tj, g0=g[0], strobe=int(tj.attrs["strobe"]), T=float(tj.attrs["period"]),
                sigma=float(tj.attrs["sigma"]), flow=tj.attrs["flow"].decode() if isinstance(tj.attrs["flow"], bytes) else str(tj.attrs["flow"]),
                mu=float(tj.attrs["mu"]), N=int(tj.attrs["N"]), wall=sum(float(f["trajectory"].attrs["wall_time"]) for f in fs),
                twall=sum(float(x.attrs["wall_time"]) for x in g))


def fit_slope(x, y):
    m = (x > 0) & (y > 0)
    if m.sum() < 2:
        return float("nan")
    return float(np.polyfit(np.log(x[m]), np.log(y[m]), 1)[0])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("files", nargs="+")
    ap.add_argument("--outdir", default=".")
    ap.add_argument("--late", type=int, default=None, help="first cycle of the phase portrait (default: half of the run)")
    a = ap.parse_args()
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(a.outdir, exist_ok=True)
    d = load(a.files)
    X, m = d["X"], d["strobe"]
    C = X[::m]                     # positions at the cycles q = 0, 1, ..., Q after the release
    Q = C.shape[0] - 1
    n = X.shape[1]
    t0 = d["t"][0]
    print(f"tracers.py: {n} tracers, {Q} cycles after the release at t = {t0:g} (mu {d['mu']:.3g}, sigma {d['sigma']:g}, N {d['N']}); "
          f"filament+tracer wall {d['wall']:.1f} s, of which tracer/probe code {d['twall']:.1f} s")
    if Q < 1:
        sys.exit("tracers.py: fewer than one cycle after the release")
    kr = np.searchsorted(d["tj"]["time"][:, 0], t0)
    # positions
    qs = sorted(set([0, min(8, Q), Q]))
    fig, axs = plt.subplots(1, len(qs), figsize=(4.4 * len(qs) + 1, 4.4), squeeze=False, layout="constrained")
    for ax, q in zip(axs[0], qs):
        R = d["tj"]["positions"][kr + q * m]
        sc = ax.scatter(C[q, :, 0], C[q, :, 1], c=d["rad"], s=3, cmap="viridis")
        ax.plot(R[:, 0], R[:, 1], "k-", lw=1.5)
        ax.set_aspect("equal"); ax.set_title(f"q = {q} cycles after the release"); ax.set_xlabel("x / L"); ax.set_ylabel("y / L")
    fig.colorbar(sc, ax=axs[0].tolist(), label="initial circle radius / L")
    fig.savefig(os.path.join(a.outdir, "tracers_positions.png"), dpi=120)
    plt.close(fig)
    # MSD
    rho2 = ((C - C[0]) ** 2).sum(2).mean(1)
    q = np.arange(Q + 1)
    sl = fit_slope(q[2:].astype(float), rho2[2:]) if Q >= 3 else float("nan")
    print("MSD <rho^2(q)>: " + " ".join(f"{v:.3e}" for v in rho2[1:min(Q, 12) + 1]) + (" ..." if Q > 12 else ""))
    print(f"MSD exponent fitted over q = 2..{Q}: {sl:.3f} (diffusion 1, ballistic 2; the paper sees between 1 and 2)")
    fig, ax = plt.subplots(figsize=(5, 4))
    ax.loglog(q[1:], rho2[1:], "o-", ms=3, label="<rho^2(q)>")
    ax.loglog(q[1:], rho2[1] * q[1:], "k--", lw=0.8, label="slope 1")
    ax.loglog(q[1:], rho2[1] * q[1:] ** 2.0, "k:", lw=0.8, label="slope 2")
    ax.set_xlabel("q (cycles)"); ax.set_ylabel("<rho^2> / L^2"); ax.legend(); ax.set_title(f"MSD, fitted exponent {sl:.2f}")
    fig.tight_layout(); fig.savefig(os.path.join(a.outdir, "tracers_msd.png"), dpi=120); plt.close(fig)
    # rank-order CDF of the in-plane per-cycle displacement
    ds = np.hypot(C[1:, :, 0] - C[:-1, :, 0], C[1:, :, 1] - C[:-1, :, 1]).ravel()
    ds = np.sort(ds)[::-1]
    P = np.arange(1, ds.size + 1) / ds.size           # P(Delta s >= ds_r) = r / n
    lo, hi = max(int(0.001 * ds.size), 1), max(int(0.1 * ds.size), 3)
    tail = fit_slope(ds[lo:hi], P[lo:hi]) if hi > lo + 1 else float("nan")
    print(f"rank-order CDF of the in-plane per-cycle displacement: {ds.size} samples, median {np.median(ds):.3e}, max {ds[0]:.3e}; "
          f"tail exponent over ranks {lo}..{hi} (largest 0.1%..10%): {tail:.2f} (the paper finds about -3)")
    fig, ax = plt.subplots(figsize=(5, 4))
    ax.loglog(ds, P, ".", ms=2, label="in-plane")
    dz = np.abs(C[1:, :, 2] - C[:-1, :, 2]).ravel()
    if dz.max() > 0:  # tracers off the filament's plane (-tracers_z): the out-of-plane component too
        dz = np.sort(dz)[::-1]
        ax.loglog(dz, np.arange(1, dz.size + 1) / dz.size, ".", ms=2, color="C2", label="|Delta z|")
        print(f"out-of-plane per-cycle displacement |Delta z|: median {np.median(dz):.3e}, max {dz[0]:.3e}")
    if np.isfinite(tail):
        xx = ds[lo:hi]
        ax.loglog(xx, P[lo] * (xx / xx[0]) ** tail, "r-", lw=1, label=f"tail slope {tail:.2f}")
    ax.legend()
    ax.set_xlabel("Delta s / L (in-plane displacement per cycle)"); ax.set_ylabel("1 - Q(Delta s)"); ax.set_title("rank-order CDF")
    fig.tight_layout(); fig.savefig(os.path.join(a.outdir, "tracers_cdf.png"), dpi=120); plt.close(fig)
    # probe phase portrait
    g = d["g0"]
    pt, pv = g["probe_time"][:, 0], g["probe_velocity"][...]
    P0 = np.array([g.attrs["probe_x"], g.attrs["probe_y"], g.attrs["probe_z"]], dtype=float)
    q0 = a.late if a.late is not None else Q // 2
    sel = pt >= t0 + q0 * d["T"] - 1e-9
    U0 = np.zeros_like(pv)
    if d["flow"] == "periodic":
        U0[:, 0] = np.sin(d["sigma"] * pt) * P0[1]
    elif d["flow"] == "steady":
        U0[:, 0] = P0[1]
    du = pv - U0
    cyc = (pt[sel] - t0) / d["T"]
    print(f"probe at ({P0[0]:g}, {P0[1]:g}, {P0[2]:g}), cycles {q0}..{Q}: {sel.sum()} samples; |U| max {np.abs(pv[sel]).max():.3e}, "
          f"disturbance |U - U0| max {np.abs(du[sel]).max():.3e}")
    fig, axs = plt.subplots(1, 3, figsize=(15, 4.4), layout="constrained")
    for ax, (i, j, lab, V) in zip(axs, ((0, 1, "U", pv), (0, 2, "U", pv), (0, 1, "U - U0", du))):
        sc = ax.scatter(V[sel, i], V[sel, j], c=cyc, s=2, cmap="plasma")
        ax.plot(V[sel, i], V[sel, j], "-", lw=0.3, color="gray")
        ax.set_xlabel(f"{lab}_{'xyz'[i]}"); ax.set_ylabel(f"{lab}_{'xyz'[j]}")
    fig.colorbar(sc, ax=axs.tolist(), label="cycles after the release")
    fig.suptitle(f"velocity at the probe ({P0[0]:g}, {P0[1]:g}, {P0[2]:.3g}), cycles {q0}..{Q}")
    fig.savefig(os.path.join(a.outdir, "tracers_probe.png"), dpi=120); plt.close(fig)
    print(f"tracers.py: wrote tracers_positions.png tracers_msd.png tracers_cdf.png tracers_probe.png in {a.outdir}")


if __name__ == "__main__":
    main()
