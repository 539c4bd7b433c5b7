#!/usr/bin/env bash
# floquet_free.sh ORBITEVOLVE ORBITFIND DMD [ANGLE]: two independent paths to the Floquet multipliers of the straight
# orbit (N = 16, mu = 2e5, sigma 0.75; the rod along -init_angle ANGLE, default 90). (1) Free evolution: a run started straight with a small mode-k perturbation,
# sampled once a period, whose snapshot differences give the leading multiplier of that symmetry class
# (tools/straight_dmd.py); mode 2 excites the antisymmetric modes, mode 3 the symmetric ones. (2) The dense
# monodromy of orbitfind in shape space (-orbit_space shape -stab_dense, finite differences of the frozen-step map).
# Passes when each free-evolution value equals one of the dense multipliers to 5e-5 relative, and the shape-space
# spectrum holds the neutral rotation multiplier 1 to 1e-6. (The curvature space is not used: it rebuilds every
# start with unstrained bonds, which at N = 16 are strained 5-14 % at the strobe time, so its multipliers are
# those of another map; docs/limits.md.) With ANGLE != 90 also:
#  - the rod at ANGLE + 180 (the same rod, beads numbered the other way) has the same dense multipliers to 1e-6;
#  - its two leading multipliers differ from the rod along y's (0.930233, 0.742319) by more than 1 %: the straight
#    rods of the family do not share their stability (bench/RESULTS.md);
#  - the mirror partner: the shear with y -> -y is the shear half a period later, so the rod that starts at
#    180 - theta(T/2) degrees (theta(T/2): this rod's orientation half a period on, from a free run) is this orbit
#    mirrored and seen half a period later, and must have the same multipliers. This is a third, independent orbit
#    and monodromy; they must agree to 2e-4 relative (the partner angle is read to 1e-6 degrees, and Newton moves
#    it along the family: 5e-5 at 70 degrees).
set -u
EVOLVE=$1 FIND=$2 DMD=$3 ANGLE=${4:-90}
PY=/usr/bin/python3
"$PY" -c 'import h5py, numpy' > /dev/null 2>&1 || { echo "floquet_free: SKIP: $PY cannot import h5py and numpy"; exit 77; }
dir="$PWD/floquet_free$ANGLE.d"
rm -rf "$dir" && mkdir -p "$dir" && cd "$dir" || exit 1
common="-N 16 -mu 2e5 -init_angle $ANGLE"
for k in 2 3; do
  "$EVOLVE" $common -init_perturb 1e-5 -init_perturb_mode $k -periods 12 -o free$k.h5 > free$k.log 2>&1 || { cat free$k.log; exit 1; }
done
# -integ_ts_type rosw (RODASP): in shape space the straight orbit is one of a family of rotated rods and D F - I is
# singular there (docs/limits.md). With the default rodas5p, Newton from the straight guess creeps at a relative
# residual ~2e-7 (0.3 % per iteration) and the multipliers of that iterate are 3e-4 off; with RODASP it converges in
# 2 iterations. The dense monodromies of both methods at the converged orbit agree to 1e-6. Newton's corrections along
# the family move the orbit along it, and the rods of the family do not share their multipliers exactly: the one found
# here depends on Newton's path (0.742294..0.742296; free evolution 0.742320 at any amplitude 1e-6..1e-5 and rtol
# 1e-10..1e-12), hence the tolerance 5e-5. The integrator tolerances are pinned to rtol 1e-10, atol 1e-12 (tighter
# than the default): at the default
# rtol = atol = 5e-11 RODASP's Newton also creeps along the family here (stagnation at 1.3e-6 relative).
"$FIND" $common -orbit_guess straight -orbit_space shape -integ_ts_type rosw -integ_ts_rtol 1e-10 -integ_ts_atol 1e-12 -stab_dense -o shape.h5 > shape.log 2>&1 || { cat shape.log; exit 1; }
if [ "$ANGLE" != 90 ]; then
  "$FIND" -N 16 -mu 2e5 -init_angle $(awk "BEGIN { print $ANGLE + 180 }") -orbit_guess straight -orbit_space shape -integ_ts_type rosw -integ_ts_rtol 1e-10 -integ_ts_atol 1e-12 -stab_dense -o flip.h5 > flip.log 2>&1 || { cat flip.log; exit 1; }
  "$EVOLVE" $common -init_perturb 0 -periods 1 -strobe 2 -o half.h5 > half.log 2>&1 || { cat half.log; exit 1; }
  partner=$("$PY" -c 'import h5py, numpy as np; R = h5py.File("half.h5", "r")["/trajectory/positions"][1]; d = R[-1] - R[0]; print("%.6f" % ((180 - np.degrees(np.arctan2(d[1], d[0]))) % 180))')
  echo "half a period on the rod is at $(awk "BEGIN { print 180 - $partner }") degrees: its mirror partner starts at $partner"
  "$FIND" -N 16 -mu 2e5 -init_angle $partner -orbit_guess straight -orbit_space shape -integ_ts_type rosw -integ_ts_rtol 1e-10 -integ_ts_atol 1e-12 -stab_dense -o partner.h5 > partner.log 2>&1 || { cat partner.log; exit 1; }
fi
"$PY" "$DMD" --skip 2 --rank 2 --show 1 free2.h5 free3.h5 | tee dmd.txt
"$PY" - << 'PYEOF'
import sys
import h5py, numpy as np
m = np.array(h5py.File("shape.h5", "r")["/floquet/multipliers"])
lam = m[:, 0] + 1j * m[:, 1]
print("shape-space multipliers:", " ".join(f"{abs(l):.6f}" for l in lam[:5]))
fails = 0
if np.min(np.abs(lam - 1)) > 1e-6:
    print("FAIL: no neutral multiplier 1 (rotation) in shape space"); fails += 1
for line in open("dmd.txt"):
    if line.startswith("#"): continue
    f = line.split("|")
    v = float(f[1].split()[0])
    e = np.min(np.abs(np.abs(lam) - v)) / v
    print(f"{f[0].split()[0]}: free evolution {v:.6f}, nearest dense multiplier off by {e:.1e} (tolerance 5e-5)")
    if e > 5e-5: fails += 1
import os
if os.path.exists("flip.h5"):
    mf = np.array(h5py.File("flip.h5", "r")["/floquet/multipliers"])
    lf = mf[:, 0] + 1j * mf[:, 1]
    k = min(len(lam), len(lf), 5)
    e = np.max(np.abs(np.sort_complex(lam[:k]) - np.sort_complex(lf[:k])))
    print(f"the rod turned by 180 degrees: multipliers {' '.join(f'{abs(l):.6f}' for l in lf[:k])}, off by {e:.1e} (tolerance 1e-6)")
    if e > 1e-6: fails += 1
    two = sorted([abs(l) for l in lam if abs(l - 1) > 1e-6], reverse=True)[:2]
    d = max(abs(two[0] - 0.930233) / 0.930233, abs(two[1] - 0.742319) / 0.742319)
    print(f"leading multipliers {two[0]:.6f} {two[1]:.6f} against the rod along y's 0.930233 0.742319: up to {d:.1%} apart (must be > 1 %)")
    if d <= 0.01: fails += 1
    mp = np.array(h5py.File("partner.h5", "r")["/floquet/multipliers"])
    lp = sorted([abs(complex(*r)) for r in mp if abs(complex(*r) - 1) > 1e-3], reverse=True)[:3]
    lt = sorted([abs(l) for l in lam if abs(l - 1) > 1e-3], reverse=True)[:3]
    e = max(abs(a - b) / a for a, b in zip(lt, lp))
    print(f"the mirror partner's multipliers {' '.join(f'{x:.6f}' for x in lp)} against {' '.join(f'{x:.6f}' for x in lt)}: {e:.1e} (tolerance 2e-4)")
    if e > 2e-4: fails += 1
sys.exit(1 if fails else 0)
PYEOF
