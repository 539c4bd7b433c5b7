#!/usr/bin/env bash
# straight_branch.sh: where the straight orbit loses stability, and how (issue #7), from one perturbed run per mu.
# Each run starts straight with a small mode perturbation and is sampled once a period; tools/straight_dmd.py
# turns the snapshots into the leading Floquet multipliers (a multiplier crossing +1: a buckled branch bifurcates;
# -1: period doubling; a complex pair: Neimark-Sacker). The runs are independent: JOBS of them at once.
#   usage: OUT=dir [N=256] [SIGMA=0.75] [PERIODS=8] [AMP=1e-5] [MODE=2] [JOBS=ncpu] [PROG=build/orbitevolve]
#          [EXTRA="orbitevolve options"] bench/straight_branch.sh mu1 mu2 ...
# PROG may be a command with arguments (the device bundle: "$B/run.sh orbitevolve"). Writes $OUT/s<mu>.h5,
# $OUT/s<mu>.log and, when python3 with h5py is there, $OUT/straight.txt.
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -uo pipefail
out=${OUT:?set OUT to the output folder}
N=${N:-256} SIGMA=${SIGMA:-0.75} PERIODS=${PERIODS:-8} AMP=${AMP:-1e-5} MODE=${MODE:-2}
JOBS=${JOBS:-$(nproc)} PROG=${PROG:-build/orbitevolve} EXTRA=${EXTRA:-}
[ $# -ge 1 ] || { echo "usage: OUT=dir bench/straight_branch.sh mu1 [mu2 ...]" >&2; exit 2; }
mkdir -p "$out"
{ echo "# $(date -u +%FT%TZ) $(git -C "$(dirname "$0")" rev-parse --short HEAD 2>/dev/null) $(uname -n) $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
  echo "# N $N sigma $SIGMA periods $PERIODS amplitude $AMP mode $MODE jobs $JOBS extra: $EXTRA"; } > "$out/straight-runs.txt"
export out N SIGMA PERIODS AMP MODE PROG EXTRA
printf '%s\n' "$@" | xargs -P "$JOBS" -I{} bash -c '
  mu={}; t0=$(date +%s.%N)
  $PROG -N $N -mu $mu -sigma $SIGMA -init_perturb $AMP -init_perturb_mode $MODE -periods $PERIODS $EXTRA \
    -o "$out/s$mu.h5" -o_overwrite > "$out/s$mu.log" 2>&1
  rc=$?; t1=$(date +%s.%N)
  printf "mu %s exit %d wall %.1f s  %s\n" "$mu" $rc "$(awk "BEGIN { print $t1 - $t0 }")" "$(grep -m1 "^Done" "$out/s$mu.log")" >> "$out/straight-runs.txt"'
cat "$out/straight-runs.txt"
py=python3; [ -x /usr/bin/python3 ] && py=/usr/bin/python3
if $py -c 'import h5py, numpy' 2> /dev/null; then
  $py "$(dirname "$0")/../tools/straight_dmd.py" --skip 2 --rank 3 "$out"/s*.h5 | tee "$out/straight.txt"
fi
