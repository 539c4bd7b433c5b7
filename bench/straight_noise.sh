#!/usr/bin/env bash
# straight_noise.sh: how far the numerical map moves an exactly straight filament off the straight orbit (x = 0 in
# curvature unknowns), which the exact flow maps to itself: max |kappa| at every T/8 of one period from the straight
# state (-init_perturb 0), for several integrators and tolerances, at N = 32, mu = 2.52e5, sigma = 0.75 (where the
# N = 32 diagram's straight branch was LOST). Along x (-init_angle 0) the filament does not turn and stays straight
# to the last bit; along y (the default 90) it turns, and a Runge-Kutta or Rosenbrock step, which combines stage
# velocities along lines of different directions with tension velocities that are not affine in arc length, leaves
# the straight manifold by its local truncation error; the compressional part of the period then amplifies that.
# In the corotating frame (-integ_frame corotating, the default for planar CPU runs) the straight
# state's velocities lie along one line and the sum stays on it: the offset is rounding.
#   usage: [BIN=build N=32 MU=2.52e5] bench/straight_noise.sh
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -euo pipefail
BIN=${BIN:-build}
N=${N:-32}
MU=${MU:-2.52e5}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cases=(
  "rodas5p rtol 1e-7, lab|-integ_frame lab -integ_ts_rtol 1e-7 -integ_ts_atol 1e-9"
  "rodas5p rtol 1e-9, lab|-integ_frame lab -integ_ts_rtol 1e-9 -integ_ts_atol 1e-11"
  "rodas5p rtol 1e-11, lab|-integ_frame lab -integ_ts_rtol 1e-11 -integ_ts_atol 1e-13"
  "rk 5dp rtol 1e-9, lab|-integ_frame lab -integ_ts_type rk -integ_ts_rk_type 5dp -integ_ts_rtol 1e-9 -integ_ts_atol 1e-11"
  "rk 5dp rtol 1e-11, lab|-integ_frame lab -integ_ts_type rk -integ_ts_rk_type 5dp -integ_ts_rtol 1e-11 -integ_ts_atol 1e-13"
  "rodas5p rtol 1e-9, lab, local drag|-integ_frame lab -hydro local -integ_ts_rtol 1e-9 -integ_ts_atol 1e-11"
  "rodas5p rtol 1e-9, lab, along x|-integ_frame lab -init_angle 0 -integ_ts_rtol 1e-9 -integ_ts_atol 1e-11"
  "rodas5p rtol 1e-7, corotating|-integ_frame corotating -integ_ts_rtol 1e-7 -integ_ts_atol 1e-9"
  "rodas5p rtol 1e-9, corotating|-integ_frame corotating -integ_ts_rtol 1e-9 -integ_ts_atol 1e-11"
  "rodas5p default, corotating|-integ_frame corotating"
  "rodas5p rtol 1e-9, corotating, local drag|-integ_frame corotating -hydro local -integ_ts_rtol 1e-9 -integ_ts_atol 1e-11"
)
echo "N = $N, mu = $MU, sigma 0.75, straight start; max |kappa| (1/L) at t = 0, T/8, ..., T; $(git rev-parse --short HEAD 2>/dev/null), $(hostname)"
i=0
for c in "${cases[@]}"; do
  name=${c%%|*}
  read -r -a opts <<< "${c#*|}"
  "$BIN/orbitevolve" -N "$N" -mu "$MU" -sigma 0.75 -periods 1 -strobe 8 -init_perturb 0 "${opts[@]}" -o "$tmp/$i.h5" > /dev/null
  /usr/bin/python3 - "$tmp/$i.h5" "$name" <<'PY'
import sys, h5py, numpy as np
k = h5py.File(sys.argv[1], 'r')['trajectory/curvature'][:]
print('%-34s' % sys.argv[2], ' '.join('%.1e' % float(np.abs(x).max()) for x in k))
PY
  i=$((i + 1))
done
