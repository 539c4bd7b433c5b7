#!/usr/bin/env bash
# orbit_scan.sh "mu1 ...": the filament's period-P orbit (shape unknowns, so it does not turn) that Newton finds from
# free evolution at each mu, with its multipliers, one orbitfind per mu, JOBS at once (issue #7: where the stable
# period-2 orbits exist, and what their leading multiplier does as mu falls towards their birth).
#   Each run: orbitfind -p P -orbit_space shape -orbit_guess GUESS -stab 1, writing $OUT/p<P>-m<mu>.{h5,log}; GUESS is
#   evolve:EVOLVE unless set (file:orbit.h5: Newton from an orbit at another mu, for orbits free evolution leaves;
#   %MU% in GUESS is replaced by each run's mu: file:dir/p2-m%MU%.h5 takes each mu's orbit from an earlier scan).
#   Table $OUT/orbits.txt, sorted by mu: mu, the free evolution's phase, Newton's result, kappa_rms of the orbit
#   (|kappa|_2 of the guess line), the net rotation over P periods, the three leading multipliers (re, im), the
#   number outside the unit circle, wall seconds.
#   usage: OUT=dir [N=64] [SIGMA=0.75] [P=2] [EVOLVE=300] [GUESS=evolve:EVOLVE] [JOBS=ncpu] [PROG=build/orbitfind] [STAB="SLEPc options"]
#          [EXTRA="options"] bench/orbit_scan.sh "mu1 ..."
# PROG may be a command with arguments (the device bundle: "$B/run.sh orbitfind").
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -uo pipefail
[ $# -eq 1 ] || { echo "usage: OUT=dir bench/orbit_scan.sh \"mu1 ...\"" >&2; exit 2; }
out=${OUT:?set OUT to the output folder}
N=${N:-64} SIGMA=${SIGMA:-0.75} P=${P:-2} EVOLVE=${EVOLVE:-300} JOBS=${JOBS:-$(nproc)} EXTRA=${EXTRA:-}
PROG=${PROG:-build/orbitfind} GUESS=${GUESS:-evolve:$EVOLVE}
STAB=${STAB:--stab_eps_nev 3 -stab_eps_ncv 12 -stab_eps_tol 1e-6}
mkdir -p "$out"
export OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-Haswell} # the kernels of the tests and timings (docs/accuracy.md)
{ echo "# $(date -u +%FT%TZ) $(git -C "$(dirname "$0")" rev-parse --short HEAD 2>/dev/null) $(uname -n) $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2) jobs $JOBS"
  echo "# N $N sigma $SIGMA p $P guess $GUESS stab: $STAB extra: $EXTRA"
  echo "# mu phase newton kappa_rms rotation_rad  m0_re m0_im  m1_re m1_im  m2_re m2_im  unstable wall_s"; } > "$out/orbits.txt"
export out N SIGMA P GUESS PROG EXTRA STAB
printf '%s\n' $1 | xargs -P "$JOBS" -I{} bash -c '
  mu={} log="$out/p$P-m{}.log" t0=$(date +%s.%N) guess=${GUESS//%MU%/{}}
  $PROG -N $N -sigma $SIGMA -mu $mu -p $P -orbit_space shape -orbit_guess $guess -stab 1 $STAB $EXTRA \
    -o "$out/p$P-m$mu.h5" -o_overwrite > "$log" 2>&1
  rc=$?; t1=$(date +%s.%N)
  phase=$(sed -n -E "s/.*free evolution over [0-9]+ periods ends ([a-z_]+) .*/\1/p" "$log" | head -n 1)
  kap=$(sed -n -E "s/.*\(\|kappa\|_2 ([0-9.e+-]+)\/L\).*/\1/p" "$log" | head -n 1)
  newton=$(grep -m1 -oE "(CONVERGED|DIVERGED)_[A-Z_]+" "$log")
  rot=$(sed -n -E "s/.*net rotation over [0-9]+ periods ([0-9.e+-]+) rad.*/\1/p" "$log" | head -n 1)
  m=$(grep -E "^ +[0-2]: [+-]" "$log" | head -n 3 | awk "{ printf \" %s %s\", \$2, \$3 }" | sed "s/i//g")
  u=$(sed -n -E "s/^ +([0-9]+) multiplier\(s\) outside the unit circle.*/\1/p" "$log" | head -n 1)
  [ -n "$m" ] || m=" - - - - - -"
  printf "%s %s %s %s %s %s %s %.1f\n" "$mu" "${phase:--}" "${newton:-exit_$rc}" "${kap:--}" "${rot:--}" "$m" "${u:--}" \
    "$(awk "BEGIN { print $t1 - $t0 }")" >> "$out/orbits.txt"'
{ grep '^#' "$out/orbits.txt"; grep -v '^#' "$out/orbits.txt" | sort -g -k1,1; } > "$out/orbits.txt.sorted" && mv "$out/orbits.txt.sorted" "$out/orbits.txt"
cat "$out/orbits.txt"
