#!/usr/bin/env bash
# straight_angles.sh: the straight orbit's leading Floquet multipliers against its orientation (issue #7).
# A straight rod at any angle theta (at the stroboscopic phase) is a periodic orbit: a rigid rod in the oscillating
# shear turns and comes back (Jeffery), so the straight state is a one-parameter family, and the first loss of
# stability of the family is at the smallest threshold over theta, not necessarily at the rod along y (-init_angle 90,
# the default start). One orbitfind per (theta, mu): the straight orbit (-orbit_guess straight -init_angle theta,
# Newton starts converged) and its multipliers by SLEPc; JOBS of them at once.
#   usage: OUT=dir [N=256] [SIGMA=0.75] [JOBS=ncpu] [PROG=build/orbitfind] [STAB="-stab_eps_nev 2 ..."]
#          [EXTRA="orbitfind options"] bench/straight_angles.sh "theta1 theta2 ..." "mu1 mu2 ..."
# PROG may be a command with arguments (the device bundle: "$B/run.sh orbitfind"). Writes $OUT/a<theta>-m<mu>.log
# and $OUT/angles.txt: theta, mu, the three leading multipliers (re, im), wall seconds.
set -uo pipefail
out=${OUT:?set OUT to the output folder}
N=${N:-256} SIGMA=${SIGMA:-0.75} JOBS=${JOBS:-$(nproc)} PROG=${PROG:-build/orbitfind} EXTRA=${EXTRA:-}
STAB=${STAB:--stab_eps_nev 3 -stab_eps_ncv 12 -stab_eps_tol 1e-7}
[ $# -eq 2 ] || { echo "usage: OUT=dir bench/straight_angles.sh \"theta1 theta2 ...\" \"mu1 mu2 ...\"" >&2; exit 2; }
mkdir -p "$out"
# OpenBLAS picks Haswell kernels on AVX-512 machines unless told (bench/cont_n256.sh)
grep -q avx512f /proc/cpuinfo && export OPENBLAS_CORETYPE=SkylakeX
{ echo "# $(date -u +%FT%TZ) $(git -C "$(dirname "$0")" rev-parse --short HEAD 2>/dev/null) $(uname -n) $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2) jobs $JOBS"
  echo "# N $N sigma $SIGMA stab: $STAB extra: $EXTRA"
  echo "# theta_deg mu  m0_re m0_im  m1_re m1_im  m2_re m2_im  wall_s"; } > "$out/angles.txt"
export out N SIGMA PROG EXTRA STAB
for a in $1; do for m in $2; do echo "$a $m"; done; done | xargs -P "$JOBS" -L 1 bash -c '
  a=$0 mu=$1 log="$out/a$0-m$1.log" t0=$(date +%s.%N)
  $PROG -N $N -sigma $SIGMA -mu $mu -init_angle $a -orbit_guess straight -orbit_adapt_tol 0 -stab 1 $STAB $EXTRA \
    -o "$out/a$a-m$mu.h5" -o_overwrite > "$log" 2>&1
  rc=$?; t1=$(date +%s.%N)
  m=$(grep -E "^ +[0-2]: [+-]" "$log" | head -n 3 | awk "{ printf \" %s %s\", \$2, \$3 }" | sed "s/i//g")
  [ $rc -eq 0 ] || m=" failed(exit $rc)"
  printf "%s %s %s %.1f\n" "$a" "$mu" "$m" "$(awk "BEGIN { print $t1 - $t0 }")" >> "$out/angles.txt"'
{ grep '^#' "$out/angles.txt"; grep -v '^#' "$out/angles.txt" | sort -g -k2,2 -k1,1; } > "$out/angles.sorted" && mv "$out/angles.sorted" "$out/angles.txt"
cat "$out/angles.txt"
