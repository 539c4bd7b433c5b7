#!/usr/bin/env bash
# straight_thresholds.sh: where the straight rod at orientation theta loses stability (issue #7): one orbitcont per
# theta along the straight orbit (-init_angle theta, curvature unknowns, which on a straight rod agree with shape
# unknowns: bench/RESULTS.md) from MU0 up to MU1 with multipliers at every point; the first located special point
# is the threshold. See bench/straight_angles.sh for why the straight state is a family in theta. JOBS at once.
#   usage: OUT=dir [N=256] [SIGMA=0.75] [JOBS=ncpu] [PROG=build/orbitcont] [STAB="-stab_dense"|SLEPc options]
#          [DS=0.03] [EXTRA="orbitcont options"] bench/straight_thresholds.sh "theta1 theta2 ..." MU0 MU1
# Writes $OUT/t<theta>.h5, $OUT/t<theta>.log and $OUT/thresholds.txt: theta, the first special point's type and mu,
# its leading multiplier, the number of points and the wall seconds ("none" if the branch stayed stable up to MU1).
set -uo pipefail
out=${OUT:?set OUT to the output folder}
N=${N:-256} SIGMA=${SIGMA:-0.75} JOBS=${JOBS:-$(nproc)} PROG=${PROG:-build/orbitcont} EXTRA=${EXTRA:-} DS=${DS:-0.03}
STAB=${STAB:--stab_eps_nev 3 -stab_eps_ncv 12 -stab_eps_tol 1e-7}
[ $# -eq 3 ] || { echo "usage: OUT=dir bench/straight_thresholds.sh \"theta1 theta2 ...\" MU0 MU1" >&2; exit 2; }
mkdir -p "$out"
grep -q avx512f /proc/cpuinfo && export OPENBLAS_CORETYPE=SkylakeX
{ echo "# $(date -u +%FT%TZ) $(git -C "$(dirname "$0")" rev-parse --short HEAD 2>/dev/null) $(uname -n) $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2) jobs $JOBS"
  echo "# N $N sigma $SIGMA mu $2 .. $3 ds $DS stab: $STAB extra: $EXTRA"
  echo "# theta_deg first_special mu |m|max points wall_s"; } > "$out/thresholds.txt"
export out N SIGMA PROG EXTRA STAB DS MU0=$2 MU1=$3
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
{ grep '^#' "$out/thresholds.txt"; grep -v '^#' "$out/thresholds.txt" | sort -g -k1,1; } > "$out/thresholds.sorted" && mv "$out/thresholds.sorted" "$out/thresholds.txt"
cat "$out/thresholds.txt"
