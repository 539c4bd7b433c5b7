#!/usr/bin/env bash
# cont_check.sh MODE FILE [FILE2 K]: checks a branch file written by orbitcont (docs/output.md, /branch).
#   fold FILE        a fold is located; the branch turns back in mu there; the located mu agrees with the minimum
#                    (maximum) of a parabola through the three regular points around the turn to 2e-4 relative; the
#                    tangent's mu component at the fold is below 1e-3; with multipliers, one real multiplier is
#                    within 2e-2 of +1 at the fold.
#   bp FILE          a branch point is located between two regular points whose numbers of unstable multipliers
#                    differ, with a real multiplier within 5e-3 of +1, near the straight orbit (kappa_rms < 0.1 and
#                    below both neighbours').
#   bpswitch FILE    after a branch point on branch 0 where the buckled branch crosses the straight orbit, a second
#                    branch starts there and is the straight branch: kappa_rms < 1e-3 x branch 0's largest at each of
#                    its >= 3 points, mu moves away from the branch point, every point converged.
#   pd FILE          a period doubling is located on the period-1 branch with a real multiplier within 2e-2 of -1, its
#                    critical vector is non-zero, and a period-2 branch follows that emanates from it: its start has
#                    period 2, lies within 5e-2 |x| of the doubling's orbit and 1e-3 of its log mu, is off the
#                    period-1 orbit along the critical vector (|cos| of the offset and the vector > 0.9), and has a
#                    real multiplier within 5e-2 of +1 (the doubling's -1, squared); every point converged.
#   restart FILE FILE2 K [NMIN]   the regular points of FILE2 (restarted from point K of FILE) equal those of FILE
#                    after K, at least NMIN (2) of them: mu to 1e-13 relative, orbit unknowns to 1e-11 relative to
#                    their norm.
#   switch FILE FILE2 K [NMIN]   FILE2 restarted with -cont_switch from point K of FILE, a located branch point or
#                    period doubling: its point 0 is that point (mu, orbit and critical vector exactly), and the branch
#                    it switches to equals the one that FILE's own run switched to (its first branch after K), at
#                    least NMIN (2) points: mu to 1e-13 relative, orbit unknowns to 1e-11 relative to their norm.
#   turns FILE       >= 4 points, every one converged (residual <= 1e-5 max(|x|, 1)), and mu turns back exactly once
#                    along the branch (it went through a fold).
#   reverse FILE FILE2 K   FILE2 restarted from point K of FILE with -cont_reverse goes back: its first new point is
#                    nearer (in orbit unknowns) to point K-1 of FILE than to point K+1, and its mu moves towards K-1's.
#   same FILE FILE2  two runs of the same branch agree exactly (points and orbits).
#   multipliers FILE FILE2  the same branch with SLEPc (FILE) and dense (FILE2) multipliers: same points, >= 3 of
#                    them, and at every point the 2 leading multipliers agree to 1e-4 relative (between points of the
#                    straight branch they change by 4-10 %, so multipliers left over from an earlier point fail).
#   turn FILE        the turn column (end-to-end turn over the map): finite everywhere, >= 3 straight or buckled points;
#                    the straight orbit's (kappa_rms < 1e-6) below 1e-7 rad; the buckled orbits' (kappa_rms > 0.1)
#                    above 1e-5 rad and growing with kappa_rms along each branch (N = 32, mu ~2e5: 1.3e-4 rad at kappa_rms 0.2, 3.4e-4 at 0.45).
#   correction FILE BOUND [FILE2]   every step of FILE's branches moved the corrected point less than BOUND steps from the
#                    prediction (|y1 - y0 - s t0|_W / s with s = t0.W (y1 - y0), the arclength condition, recomputed from
#                    the points, orbits and tangents); FILE2, the same step without the bound, moved it more than BOUND
#                    (so that the bound was what decided).
# Needs /usr/bin/python3 with h5py and numpy: exits 77 (skipped) without them.
set -u
py=/usr/bin/python3
[ -x $py ] || { echo "cont_check: SKIP: no $py"; exit 77; }
$py -c "import h5py, numpy" 2> /dev/null || { echo "cont_check: SKIP: $py has no h5py/numpy"; exit 77; }
exec $py - "$@" <<'PYEOF'
import sys, h5py, numpy as np
REG, START, END, FOLD, BP, PD, NS = range(7)
fails = []
def check(cond, msg):
    print(("ok    " if cond else "FAIL  ") + msg)
    if not cond: fails.append(msg)
def load(path):
    f = h5py.File(path, "r")
    d = {k: f["/branch/" + k][...] for k in ["points", "multipliers", "x", "tangents", "vectors"]}
    d["attrs"] = dict(f["/branch"].attrs)
    return d
mode, path = sys.argv[1], sys.argv[2]
b = load(path)
P, M = b["points"], b["multipliers"]
typ, mu = P[:, 2].astype(int), P[:, 3]
for r, m in zip(P, M):
    print("  branch %d p %d %-2d mu %.8e kappa_rms %.5f unstable %2d  m0 %+.5f%+.5fi" % (r[0], r[1], r[2], r[3], r[4], r[7], m[0], m[1]))
check(np.all(np.isfinite(P)) and np.all(np.isfinite(b["x"])), "all values finite")
if mode == "fold":
    folds = np.where(typ == FOLD)[0]
    check(len(folds) >= 1, "a fold is located (%d)" % len(folds))
    if len(folds):
        i = folds[0]
        reg = [j for j in range(len(P)) if typ[j] != FOLD and P[j, 0] == P[i, 0]]
        k = max(j for j in range(len(reg)) if reg[j] < i)   # the regular point just before the fold row
        lo, hi = reg[k - 1:k + 1], reg[k + 1:k + 2]
        tri = lo + hi
        check(len(tri) == 3, "three regular points around the fold: %s" % tri)
        # the branch turns: mu moves one way before the fold, the other way after it
        after = reg[k + 1:k + 3]
        check(len(after) == 2, "two regular points after the fold")
        if len(after) == 2:
            d1, d2 = mu[tri[1]] - mu[tri[0]], mu[after[1]] - mu[after[0]]
            check(d1 * d2 < 0, "mu turns back at the fold (%.3e before, %.3e after)" % (d1, d2))
        # parabola through (s, log mu) with s the cumulative weighted arclength, extremum vs located fold
        X = b["x"]; m = X.shape[1]
        def dist(a, c): return np.sqrt(np.sum((X[a] - X[c]) ** 2) / m + (np.log(mu[a]) - np.log(mu[c])) ** 2)
        s = np.array([0, dist(tri[0], tri[1]), dist(tri[0], tri[1]) + dist(tri[1], tri[2])])
        c2, c1, c0 = np.polyfit(s, np.log(mu[tri]), 2)
        lfit = c0 - c1 * c1 / (4 * c2)
        err = abs(np.exp(lfit) - mu[i]) / mu[i]
        check(err < 2e-4, "located fold mu %.8e vs parabola %.8e: %.1e relative (tolerance 2e-4)" % (mu[i], np.exp(lfit), err))
        tl = b["tangents"][i, -1]
        check(abs(tl) < 1e-3, "tangent mu component at the fold %.2e (tolerance 1e-3)" % tl)
        if P[i, 12] > 0:
            mm = M[i].reshape(-1, 2)[: int(P[i, 12])]
            real = mm[mm[:, 1] == 0, 0]
            dd = np.min(np.abs(real - 1)) if len(real) else np.inf
            check(dd < 2e-2, "a real multiplier within %.2e of +1 at the fold (tolerance 2e-2)" % dd)
elif mode == "bp":
    bps = np.where(typ == BP)[0]
    check(len(bps) >= 1, "a branch point is located (%d)" % len(bps))
    if len(bps):
        i = bps[0]
        reg = [j for j in range(len(P)) if typ[j] != BP and P[j, 0] == P[i, 0]]
        before = max(j for j in reg if j < i); after = min(j for j in reg if j > i)
        check(P[before, 7] != P[after, 7], "unstable count changes across it (%d -> %d)" % (P[before, 7], P[after, 7]))
        mm = M[i].reshape(-1, 2)[: int(P[i, 12])]
        real = mm[mm[:, 1] == 0, 0]
        dd = np.min(np.abs(real - 1)) if len(real) else np.inf
        check(dd < 5e-3, "a real multiplier within %.2e of +1 at mu = %.6e (tolerance 5e-3)" % (dd, mu[i]))
        k = P[i, 4]
        check(k < 0.1 and k < P[before, 4] and k < P[after, 4], "near the straight orbit: kappa_rms %.3e < 0.1 and below its neighbours (%.3e, %.3e)" % (k, P[before, 4], P[after, 4]))
elif mode == "bpswitch":
    # the branch through the branch point here is the buckled one crossing the straight orbit (a pitchfork): the
    # switch must land on the other branch there, the straight one (kappa_rms ~ 0 at every point, mu moving)
    bps = np.where((typ == BP) & (P[:, 0] == 0))[0]
    check(len(bps) >= 1, "a branch point is located on branch 0 (%d)" % len(bps))
    new = np.where(P[:, 0] == 1)[0]
    check(len(new) >= 3, "a second branch with at least 3 points follows (%d)" % len(new))
    if len(bps) and len(new) >= 3:
        i = bps[0]
        check(typ[new[0]] == START, "the new branch begins with a start point")
        kmax = P[new, 4].max()
        check(kmax < 1e-3 * max(P[P[:, 0] == 0, 4].max(), 1e-300), "the new branch is the straight one: max kappa_rms %.2e < 1e-3 x branch 0's max (%.2e)" % (kmax, P[P[:, 0] == 0, 4].max()))
        dl = np.abs(np.log(mu[new[-1]]) - np.log(mu[i]))
        check(dl > 1e-3, "it moves in mu: |log mu - log mu_BP| = %.2e at its last point (> 1e-3)" % dl)
        check(np.all(P[new, 6] <= 1e-5 * np.maximum(np.linalg.norm(b["x"][new], axis=1), 1)), "every point converged: residual <= 1e-5 max(|x|, 1) (largest %.2e)" % P[new, 6].max())
elif mode == "pd":
    pds = np.where((typ == PD) & (P[:, 1] == 1))[0]
    check(len(pds) >= 1, "a period doubling is located on the period-1 branch (%d)" % len(pds))
    if len(pds):
        i = pds[0]
        mm = M[i].reshape(-1, 2)[: int(P[i, 12])]
        real = mm[mm[:, 1] == 0, 0]
        dd = np.min(np.abs(real + 1)) if len(real) else np.inf
        check(dd < 2e-2, "a real multiplier within %.2e of -1 at mu = %.6e (tolerance 2e-2)" % (dd, mu[i]))
        check(np.linalg.norm(b["vectors"][i]) > 0, "the critical eigenvector is stored")
    two = np.where(P[:, 1] == 2)[0]
    check(len(two) >= 2, "a period-2 branch follows (%d points)" % len(two))
    if len(two) and len(pds):
        j, i = two[0], pds[0]
        check(typ[j] == START, "the period-2 branch starts with a start point")
        xi, xj, v = b["x"][i], b["x"][j], b["vectors"][i]
        off = xj - xi
        dx = np.linalg.norm(off) / np.linalg.norm(xi)
        check(0 < dx < 5e-2, "its start is near the doubling's orbit: |x - x_PD| = %.2e |x_PD| (in (0, 5e-2))" % dx)
        dl = abs(np.log(mu[j]) - np.log(mu[i]))
        check(dl < 1e-3, "and near its mu: |log mu - log mu_PD| = %.2e (< 1e-3)" % dl)
        cs = abs(off @ v) / max(np.linalg.norm(off) * np.linalg.norm(v), 1e-300)
        check(cs > 0.9, "the offset is along the critical vector: |cos| = %.4f (> 0.9)" % cs)
        mm = M[j].reshape(-1, 2)[: int(P[j, 12])]
        real = mm[mm[:, 1] == 0, 0]
        dd = np.min(np.abs(real - 1)) if len(real) else np.inf
        check(dd < 5e-2, "a real multiplier within %.2e of +1 at its start (tolerance 5e-2)" % dd)
        check(np.all(P[two, 6] <= 1e-5 * np.maximum(np.linalg.norm(b["x"][two], axis=1), 1)), "every period-2 point converged: residual <= 1e-5 max(|x|, 1) (largest %.2e)" % P[two, 6].max())
elif mode == "restart":
    c, K = load(sys.argv[3]), int(sys.argv[4])
    nmin = int(sys.argv[5]) if len(sys.argv) > 5 else 2
    A = [j for j in range(K + 1, len(P)) if typ[j] in (REG, END)]
    Bi = [j for j in range(1, len(c["points"])) if int(c["points"][j, 2]) in (REG, END)]
    n = min(len(A), len(Bi))
    check(n >= nmin, "at least %d continued points to compare (%d)" % (nmin, n))
    check(abs(c["points"][0, 3] - mu[K]) == 0, "the restart starts at point %d's mu exactly" % K)
    for a, q in zip(A[:n], Bi[:n]):
        em = abs(c["points"][q, 3] - mu[a]) / mu[a]
        ex = np.linalg.norm(c["x"][q] - b["x"][a]) / max(np.linalg.norm(b["x"][a]), 1e-300)
        check(em <= 1e-13 and ex <= 1e-11, "point %d vs restarted %d: mu %.1e, x %.1e relative" % (a, q, em, ex))
elif mode == "switch":
    c, K = load(sys.argv[3]), int(sys.argv[4])
    nmin = int(sys.argv[5]) if len(sys.argv) > 5 else 2
    C = c["points"]
    check(int(C[0, 2]) == typ[K] and typ[K] in (BP, PD), "the restart's point 0 is point %d, a located %s" % (K, "branch point" if typ[K] == BP else "period doubling"))
    check(C[0, 3] == mu[K] and np.array_equal(c["x"][0], b["x"][K]) and np.array_equal(c["vectors"][0], b["vectors"][K]), "with point %d's mu, orbit and critical vector exactly" % K)
    starts = [j for j in range(K + 1, len(P)) if typ[j] == START]
    check(len(starts) >= 1, "FILE has a branch that starts after point %d" % K)
    cs = [j for j in range(1, len(C)) if int(C[j, 2]) == START]
    check(len(cs) >= 1, "the restart has a switched branch")
    if starts and cs:
        A = [j for j in range(starts[0], len(P)) if P[j, 0] == P[starts[0], 0] and typ[j] in (START, REG, END)]
        Bi = [j for j in range(cs[0], len(C)) if C[j, 0] == C[cs[0], 0] and int(C[j, 2]) in (START, REG, END)]
        n = min(len(A), len(Bi))
        check(n >= nmin, "at least %d points of the switched branch to compare (%d)" % (nmin, n))
        check(C[cs[0], 1] == P[starts[0], 1], "the same period (%d)" % P[starts[0], 1])
        for a, q in zip(A[:n], Bi[:n]):
            em = abs(C[q, 3] - mu[a]) / mu[a]
            ex = np.linalg.norm(c["x"][q] - b["x"][a]) / max(np.linalg.norm(b["x"][a]), 1e-300)
            check(em <= 1e-13 and ex <= 1e-11, "point %d vs switched-from-the-restart %d: mu %.1e, x %.1e relative" % (a, q, em, ex))
elif mode == "turns":
    reg = [j for j in range(len(P)) if typ[j] in (START, REG, END)]
    xn = np.maximum(np.linalg.norm(b["x"][reg], axis=1), 1)
    check(len(reg) >= 4 and np.all(P[reg, 6] <= 1e-5 * xn), "%d points, every one converged: residual <= 1e-5 max(|x|, 1) (largest %.2e)" % (len(reg), (P[reg, 6] / xn).max()))
    d = np.sign(np.diff(mu[reg]))
    check(np.count_nonzero(d[1:] != d[:-1]) == 1, "mu turns back exactly once along the branch (steps: %s)" % "".join("+" if v > 0 else "-" for v in d))
elif mode == "reverse":
    c, K = load(sys.argv[3]), int(sys.argv[4])
    check(len(c["points"]) >= 2 and K >= 1 and K + 1 < len(P), "a continued point and neighbours of point %d" % K)
    if len(c["points"]) >= 2 and K >= 1 and K + 1 < len(P):
        x1 = c["x"][1]
        db, df = np.linalg.norm(x1 - b["x"][K - 1]), np.linalg.norm(x1 - b["x"][K + 1])
        check(db < df, "the first new point is nearer point %d (%.3g) than point %d (%.3g)" % (K - 1, db, K + 1, df))
        check((c["points"][1, 3] - mu[K]) * (mu[K - 1] - mu[K]) > 0, "mu moves from %.6e towards %.6e (to %.6e)" % (mu[K], mu[K - 1], c["points"][1, 3]))
elif mode == "same":
    c = load(sys.argv[3])
    check(c["points"].shape == P.shape, "same number of points (%s, %s)" % (P.shape, c["points"].shape))
    if c["points"].shape == P.shape:
        check(np.array_equal(c["points"][:, :7], P[:, :7]) and np.array_equal(c["x"], b["x"]), "points and orbits bitwise equal")
elif mode == "multipliers":
    c = load(sys.argv[3])
    check(c["points"].shape == P.shape and len(P) >= 3, "same number of points, >= 3 (%s, %s)" % (P.shape, c["points"].shape))
    if c["points"].shape == P.shape:
        check(np.array_equal(c["points"][:, 3], mu), "the same mu at every point")
        for i in range(len(P)):
            a, d = M[i].reshape(-1, 2)[:2], c["multipliers"][i].reshape(-1, 2)[:2]
            e = np.abs((a[:, 0] + 1j * a[:, 1]) - (d[:, 0] + 1j * d[:, 1])).max() / np.abs(d[0, 0] + 1j * d[0, 1])
            check(e <= 1e-4, "point %d, mu %.6e: SLEPc %s against dense %s: %.1e relative (tolerance 1e-4)" % (i, mu[i], np.round(a[:, 0], 6), np.round(d[:, 0], 6), e))
        m0 = np.abs(M[:, 0] + 1j * M[:, 1])
        check(np.ptp(m0) > 1e-3, "the leading multiplier changes along the branch (%s)" % np.round(m0, 6))
elif mode == "turn":
    check(P.shape[1] == 15 and b["attrs"]["columns"].decode().endswith(",turn"), "a turn column (15 columns)")
    turn, kr = P[:, 14], P[:, 4]
    st, bu = kr < 1e-6, kr > 0.1
    check(np.all(np.isfinite(turn)) and np.sum(st) + np.sum(bu) >= 3, "finite; %d straight and %d buckled points" % (np.sum(st), np.sum(bu)))
    if np.any(st): check(np.all(np.abs(turn[st]) < 1e-7), "straight orbits return unturned: max |turn| %.1e (tolerance 1e-7)" % np.max(np.abs(turn[st])))
    if np.any(bu): check(np.all(np.abs(turn[bu]) > 1e-5), "buckled orbits turn: min |turn| %.1e (> 1e-5)" % np.min(np.abs(turn[bu])))
    for br in np.unique(P[bu, 0]):
        sel = bu & (P[:, 0] == br)
        o = np.argsort(kr[sel])
        check(np.all(np.diff(np.abs(turn[sel][o])) > 0), "branch %d: |turn| grows with kappa_rms over its %d buckled points" % (br, np.sum(sel)))
elif mode == "correction":
    def ratios(d):
        P, X, T = d["points"], d["x"], d["tangents"]
        m = X.shape[1]
        W = lambda a, c: a[:m] @ c[:m] / m + a[m] * c[m]
        out = []
        for i in range(len(P) - 1):
            if P[i, 0] != P[i + 1, 0] or P[i + 1, 2] in (FOLD, BP, PD, NS): continue
            y0, y1 = np.append(X[i], np.log(P[i, 3])), np.append(X[i + 1], np.log(P[i + 1, 3]))
            t = T[i] / np.sqrt(W(T[i], T[i]))
            s = W(t, y1 - y0)
            r = y1 - y0 - s * t
            out.append(np.sqrt(W(r, r)) / abs(s))
        return np.array(out)
    bound = float(sys.argv[3])
    r = ratios(b)
    check(len(r) >= 1 and np.all(r <= bound), "every step's correction below %g steps: %s" % (bound, np.round(r, 4)))
    if len(sys.argv) > 4:
        r2 = ratios(load(sys.argv[4]))
        check(len(r2) >= 1 and np.any(r2 > bound), "without the bound the step moved it more: %s" % np.round(r2, 4))
else:
    check(False, "unknown mode " + mode)
print("cont_check: %s" % ("FAIL" if fails else "OK"))
sys.exit(1 if fails else 0)
PYEOF
