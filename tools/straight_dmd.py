#!/usr/bin/python3
"""Leading Floquet multipliers of the straight orbit from stroboscopic snapshots of a slightly perturbed run.

Near the straight orbit (kappa = 0) the stroboscopic map is linear, kappa_{k+1} = D kappa_k, so the snapshots
kappa_0 .. kappa_n of one run span a Krylov space of D. The Ritz values of D on that space (Arnoldi on the
snapshot sequence, i.e. exact dynamic mode decomposition with an SVD-truncated basis) approximate the multipliers
of largest modulus. One run of n periods therefore replaces the tangent maps a Krylov eigensolver would need.
Ritz values that carry less than 5 % of the last snapshot difference are dropped (noise fitted by the extra rank).
The test of linearity is the user's: two perturbation amplitudes must give the same multipliers.
The integrator's error adds nearly the same small vector e every period, so the sampled map is affine,
kappa_{k+1} = D kappa_k + e, with a fixed point near 0 that is not 0; an affine fit would show a spurious
multiplier 1. The differences d_k = kappa_{k+1} - kappa_k obey d_{k+1} = D d_k exactly, so the Ritz values are
taken from them.

usage: straight_dmd.py [--skip k] [--rank r] run1.h5 [run2.h5 ...]   (orbitevolve outputs, -strobe 1)
prints per file: mu, |kappa| growth of the last period, and the leading Ritz values (modulus, argument/pi).
"""
import argparse
import sys

import h5py
import numpy as np


def ritz(K, rank, rcond=1e-10):
    """Ritz values of the linear map taking columns 0..n-1 of K to 1..n (exact DMD)."""
    X, Y = K[:, :-1], K[:, 1:]
    U, s, Vt = np.linalg.svd(X, full_matrices=False)
    r = int(np.sum(s > rcond * s[0]))
    r = min(r, rank) if rank else r
    U, s, Vt = U[:, :r], s[:r], Vt[:r]
    A = U.T @ Y @ Vt.T @ np.diag(1 / s)
    lam, W = np.linalg.eig(A)
    resid = np.linalg.norm(Y - U @ A @ U.T @ X) / np.linalg.norm(Y)
    # weight of each Ritz vector in the last snapshot: a value the data barely contain (noise fitted by the
    # extra rank) has a small weight and is not reported as the leading multiplier
    b = np.linalg.lstsq(W, U.T @ X[:, 0], rcond=None)[0]
    w = np.abs(b) * np.abs(lam) ** (X.shape[1])
    w = w / w.max()
    lam = np.where(w >= 0.05, lam, 0 * lam)  # drop the weightless ones
    keep = np.abs(lam) > 0
    lam = lam[keep]
    return lam[np.argsort(-np.abs(lam))], resid


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("files", nargs="+")
    ap.add_argument("--skip", type=int, default=1, help="snapshots to drop at the start (the initial transient)")
    ap.add_argument("--rank", type=int, default=0, help="at most this many Ritz values (0: as many as the data allow)")
    ap.add_argument("--plot", help="PNG: leading multiplier against mu, one line per N")
    ap.add_argument("--show", type=int, default=4, help="Ritz values printed per file")
    a = ap.parse_args()
    rows = []
    print("# file mu N snapshots growth_last_period cos_last_period relres | leading Ritz values: modulus arg/pi")
    for fn in a.files:
        with h5py.File(fn, "r") as f:
            K = np.array(f["/trajectory/curvature"]).T  # (N - 2) x snapshots
            mu = float(f["/trajectory"].attrs["mu"])
            N = K.shape[0] + 2
        K = K[:, a.skip:]
        if K.shape[1] < 4:
            sys.exit(f"{fn}: needs at least {a.skip + 4} snapshots (run more periods)")
        nk = np.linalg.norm(K, axis=0)
        growth = nk[-1] / nk[-2]
        cosl = K[:, -1] @ K[:, -2] / (nk[-1] * nk[-2])
        Kd = np.diff(K, axis=1)
        lam, res = ritz(Kd / np.linalg.norm(Kd[:, 0]), a.rank)
        vals = "  ".join(f"{abs(l):.5f} {np.angle(l) / np.pi:+.4f}" for l in lam[: a.show])
        print(f"{fn} {mu:.6g} {N} {K.shape[1]} {growth:.5f} {cosl:+.4f} {res:.1e} | {vals}")
        rows.append((N, mu, lam[0]))
    if a.plot:
        plot(rows, a.plot)


def plot(rows, out):
    """Leading multiplier (modulus; negative for a real negative one) against mu per N, the crossing of +1 interpolated and marked."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for N in sorted({r[0] for r in rows}):
        pts = sorted((mu, l) for n, mu, l in rows if n == N)
        mu = np.array([p[0] for p in pts])
        m = np.array([-abs(l) if l.imag == 0 and l.real < 0 else abs(l) for _, l in pts])  # real negative: signed
        line, = ax.plot(mu, m, "o-", label=f"N = {N}")
        k = np.nonzero((m[:-1] < 1) & (m[1:] >= 1))[0]
        for i in k:
            mc = mu[i] + (1 - m[i]) * (mu[i + 1] - mu[i]) / (m[i + 1] - m[i])
            ax.axvline(mc, color=line.get_color(), ls=":", lw=1)
            ax.annotate(f"{mc:.3g}", (mc, 1), textcoords="offset points", xytext=(3, -12), color=line.get_color(), fontsize=8)
    ax.axhline(1, color="k", lw=0.8)
    ax.set_xlabel("mu")
    ax.set_ylabel("leading Floquet multiplier of the straight orbit")
    ax.set_title("straight orbit, sigma = 0.75: multiplier crossing +1 (from free evolution)", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
