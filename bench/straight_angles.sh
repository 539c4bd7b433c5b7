#!/usr/bin/env bash
# straight_angles.sh: the straight rod's stability against its orientation (issue #7).
# A straight rod at any angle theta (at the stroboscopic phase) is a periodic orbit: a rigid rod in the oscillating
# shear turns and comes back (Jeffery), so the straight state is a one-parameter family, and the first loss of
# stability of the family is at the smallest threshold over theta, not necessarily at the rod along y (-init_angle 90,
# the default start). Curvature unknowns, which on a straight rod agree with shape unknowns (bench/RESULTS.md).
#   multipliers "theta1 ..." "mu1 ...": one orbitfind per (theta, mu): the straight orbit (-orbit_guess straight
#       -init_angle theta, Newton starts converged) and its multipliers. Writes $OUT/a<theta>-m<mu>.{h5,log} and
#       $OUT/angles.txt: theta, mu, the three leading multipliers (re, im), wall seconds.
#   thresholds "theta1 ..." MU0 MU1: one orbitcont per theta along the straight rod from MU0 up to MU1, multipliers at
#       every point, steps DS in log mu; the first located special point is the threshold. Writes
#       $OUT/t<theta>.{h5,log} and $OUT/thresholds.txt: theta, the first special point's type and mu, its largest
#       |m|, the number of points, wall seconds ("none" if the rod stayed stable up to MU1).
#   usage: OUT=dir [N=256] [SIGMA=0.75] [JOBS=ncpu] [PROG=build/orbitfind|orbitcont] [STAB="-stab_dense"|SLEPc options]
#          [DS=0.03] [EXTRA="options"] bench/straight_angles.sh multipliers|thresholds ...
# PROG may be a command with arguments (the device bundle: "$B/run.sh orbitfind"). JOBS runs at once.
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -uo pipefail
mode=${1:-}; shift || true
case "$mode:$#" in
multipliers:2) table=angles.txt cols="theta_deg mu  m0_re m0_im  m1_re m1_im  m2_re m2_im  wall_s" range="" ;;
thresholds:3) table=thresholds.txt cols="theta_deg first_special mu |m|max points wall_s" range="mu $2 .. $3 ds ${DS:-0.03} " ;;
*) echo "usage: OUT=dir bench/straight_angles.sh multipliers \"theta1 ...\" \"mu1 ...\" | thresholds \"theta1 ...\" MU0 MU1" >&2; exit 2 ;;
esac
out=${OUT:?set OUT to the output folder}
N=${N:-256} SIGMA=${SIGMA:-0.75} JOBS=${JOBS:-$(nproc)} EXTRA=${EXTRA:-} DS=${DS:-0.03}
[ "$mode" = multipliers ] && PROG=${PROG:-build/orbitfind} || PROG=${PROG:-build/orbitcont}
STAB=${STAB:--stab_eps_nev 3 -stab_eps_ncv 12 -stab_eps_tol 1e-7}
mkdir -p "$out"
export OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-Haswell} # the kernels of the tests and timings (docs/accuracy.md)
{ echo "# $(date -u +%FT%TZ) $(git -C "$(dirname "$0")" rev-parse --short HEAD 2>/dev/null) $(uname -n) $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2) jobs $JOBS"
  echo "# N $N sigma $SIGMA ${range}stab: $STAB extra: $EXTRA"
  echo "# $cols"; } > "$out/$table"
export out N SIGMA PROG EXTRA STAB DS
if [ "$mode" = multipliers ]; then
  for a in $1; do for m in $2; do echo "$a $m"; done; done | xargs -P "$JOBS" -L 1 bash -c '
    a=$0 mu=$1 log="$out/a$0-m$1.log" t0=$(date +%s.%N)
    $PROG -N $N -sigma $SIGMA -mu $mu -init_angle $a -orbit_guess straight -orbit_adapt_tol 0 -stab 1 $STAB $EXTRA \
      -o "$out/a$a-m$mu.h5" -o_overwrite > "$log" 2>&1
    rc=$?; t1=$(date +%s.%N)
    m=$(grep -E "^ +[0-2]: [+-]" "$log" | head -n 3 | awk "{ printf \" %s %s\", \$2, \$3 }" | sed "s/i//g")
    [ $rc -eq 0 ] || m=" failed(exit $rc)"
    printf "%s %s %s %.1f\n" "$a" "$mu" "$m" "$(awk "BEGIN { print $t1 - $t0 }")" >> "$out/angles.txt"'
  sortkeys="-k2,2 -k1,1"
else
  export MU0=$2 MU1=$3
  # the straight rod off the axes leaves the straight manifold by the map error (~2e-7 at N = 256, theta = 75): the
  # corrector's and Newton's absolute tolerances are set above it
  printf '%s\n' $1 | xargs -P "$JOBS" -I{} bash -c '
    a={} log="$out/t{}.log" t0=$(date +%s.%N)
    $PROG -N $N -sigma $SIGMA -init_angle $a -mu $MU0 -orbit_guess straight -orbit_adapt_tol 0 -snes_atol 1e-6 -cont_atol 1e-6 \
      -cont_ds $DS -cont_ds_max $DS -cont_mu_max $MU1 -cont_max_steps 40 -cont_monitor $STAB $EXTRA -o "$out/t$a.h5" -o_overwrite > "$log" 2>&1
    rc=$?; t1=$(date +%s.%N)
    sp=$(grep -m1 -E "^  cont +[0-9]+ .*(branch point|fold|period doubling|Neimark-Sacker)$" "$log")
    np=$(grep -c -E "^  cont +[0-9]+ " "$log")
    if [ -n "$sp" ]; then
      r=$(echo "$sp" | awk "{ for (i = 1; i <= NF; i++) { if (\$i == \"mu\") m = \$(i + 1); if (\$i == \"|m|max\") x = \$(i + 1) } } END { print m, x }")
      t=$(echo "$sp" | sed -E "s/.*turn [^ ]+  //" | tr " " "_")
    else r="- -"; t=none; fi
    [ $rc -eq 0 ] || t="$t(exit_$rc)"
    printf "%s %s %s %s %.1f\n" "$a" "$t" "$r" "$np" "$(awk "BEGIN { print $t1 - $t0 }")" >> "$out/thresholds.txt"'
  sortkeys="-k1,1"
fi
{ grep '^#' "$out/$table"; grep -v '^#' "$out/$table" | sort -g $sortkeys; } > "$out/$table.sorted" && mv "$out/$table.sorted" "$out/$table"
cat "$out/$table"
