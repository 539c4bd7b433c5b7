#!/usr/bin/python3
"""Symmetry class of a branch file's orbits and critical vectors (issue #7): is a branch point symmetry-breaking?

The oscillating shear is invariant under the point reflection (x, y) -> (-x, -y), which maps a filament's shape
kappa(s) to -kappa(1 - s) (beads renumbered from the other end). An orbit is symmetric when kappa(s) = -kappa(1 - s)
(the straight orbit trivially, the buckled S-shaped orbits of sigma 0.75 too). At a multiplier +1 whose eigenvector
v has the orbit's symmetry (dkappa(s) = -dkappa(1 - s)) the branch generically folds or crosses another symmetric
branch; when v has the other parity (dkappa(s) = +dkappa(1 - s)) the orbit's symmetry breaks there: a pitchfork,
two mirror-image asymmetric branches. Prints, for each chosen point, the orbit's and the vector's parity defects
|k(s) + k(1 - s)| / |k| (0: symmetric) and |k(s) - k(1 - s)| / |k| (0: the other parity).

Shape unknowns (bead positions, bead 0 at the origin) are turned into curvature by the bonds' turning angles; the
vector's curvature is a central difference of that.

usage: branch_symmetry.py branch.h5 [point ...]   (default: every special point)
       branch_symmetry.py orbit.h5                 (an orbitfind file: each strobe state's parity, and for p >= 2
                                                    |k_j + k_0| / |k_0|, how near state j is to the mirror image of state 0)
exits 1 if a point's orbit or vector is in neither class (both defects > --tol, default 1e-3), or, with
--expect keeps|breaks, if a point's vector does not keep (break) its orbit's symmetry.
"""
import argparse
import sys

import h5py
import numpy as np

TYPES = ["regular", "start", "end", "fold", "branch point", "period doubling", "Neimark-Sacker"]


def kappa(pos):
    b = np.diff(pos, axis=0)
    th = np.arctan2(b[:, 1], b[:, 0])
    return np.angle(np.exp(1j * np.diff(th))) / np.linalg.norm(b, axis=1).mean()


def parity(k):
    n = np.linalg.norm(k)
    return np.linalg.norm(k + k[::-1]) / n, np.linalg.norm(k - k[::-1]) / n


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("file")
    ap.add_argument("points", nargs="*", type=int)
    ap.add_argument("--tol", type=float, default=1e-3)
    ap.add_argument("--expect", choices=["keeps", "breaks"])
    a = ap.parse_args()
    f = h5py.File(a.file, "r")
    if "/branch" not in f and "/orbit/curvature" in f:
        K = f["/orbit/curvature"][...]
        R = f["/orbit/positions"][...]
        print("# %s: state | +defect -defect | kappa_rms | |k_j + k_0|/|k_0| |k_j - k_0|/|k_0| | end-to-end angle (deg)" % a.file)
        for j in range(len(K)):
            kp = parity(K[j])
            d = R[j][-1] - R[j][0]
            print("%3d | %.1e %.1e | %.4f | %.3e %.3e | %.1f" % (j, kp[0], kp[1], np.sqrt(np.mean(K[j] ** 2)), np.linalg.norm(K[j] + K[0]) / np.linalg.norm(K[0]),
                  np.linalg.norm(K[j] - K[0]) / np.linalg.norm(K[0]), np.degrees(np.arctan2(d[1], d[0]))))
        return
    g = f["/branch"]
    space = g.attrs.get("space", b"curvature")
    space = space.decode() if isinstance(space, bytes) else str(space)
    P, X, V = g["points"][...], g["x"][...], g["vectors"][...]
    pts = a.points or [i for i in range(len(P)) if int(P[i, 2]) >= 3]
    bad = 0
    print("# %s (%s unknowns): point type mu | orbit +defect -defect | vector +defect -defect | verdict" % (a.file, space))
    for i in pts:
        if space == "shape":
            topos = lambda x: np.vstack([[0.0, 0.0], x.reshape(-1, 2)])
            k = kappa(topos(X[i]))
            h = 1e-6
            dk = (kappa(topos(X[i] + h * V[i])) - kappa(topos(X[i] - h * V[i]))) / (2 * h)
        else:
            k, dk = X[i], V[i]
        if np.linalg.norm(dk) == 0:  # a regular point: the orbit's parity only
            kp = parity(k) if np.linalg.norm(k) > 1e-8 else (0.0, float("nan"))
            print("%3d %-15s %.6e | %.3e %.3e | no critical vector stored" % (i, TYPES[int(P[i, 2])], P[i, 3], kp[0], kp[1]))
            continue
        kp = parity(k) if np.linalg.norm(k) > 1e-8 else (0.0, float("nan"))  # a straight orbit is symmetric
        vp = parity(dk)
        if kp[0] > a.tol and kp[1] > a.tol or min(vp) > a.tol:
            verdict = "no clear symmetry class"
            bad += 1
        elif kp[0] <= a.tol and vp[0] <= a.tol:
            verdict = "the vector keeps the orbit's symmetry"
        elif kp[0] <= a.tol:
            verdict = "the vector breaks the orbit's symmetry: symmetry-breaking (pitchfork)"
        else:
            verdict = "the orbit has the other parity (kappa(s) = kappa(1 - s))"
        print("%3d %-15s %.6e | %.1e %.1e | %.1e %.1e | %s" % (i, TYPES[int(P[i, 2])], P[i, 3], kp[0], kp[1], vp[0], vp[1], verdict))
        if a.expect and not verdict.startswith("the vector " + a.expect):
            print("    FAIL: expected the vector to %s the orbit's symmetry" % ("keep" if a.expect == "keeps" else "break"))
            bad += 1
    if not pts:
        print("FAIL: no special points in %s" % a.file)
        bad += 1
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
