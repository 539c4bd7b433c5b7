#!/usr/bin/env bash
# ck_ratio.sh: issue #2's comparison at N = 256, one period: rodas5p (default rtol 1e-9 atol 1e-11, bench/period.py's
# setting) against the paper's Cash-Karp (options/paper-cashkarp.opts), both timed the same way and compared with one
# reference; the rodas5p runs come before and after the (long) Cash-Karp runs so that a load change shows.
#   usage: REF=<reference.h5, e.g. period.py's rodasp 1e-13 run> [BIN=build] [OUT=ck-ratio] [REPEATS=2]
#          [RTOLS="1e-9"] [CK_ATOLS="7.8125e-7"] [RODAS_OPTS="-integ_frame corotating"] bench/ck_ratio.sh
# The log's header records OPENBLAS_CORETYPE (the tests and timings use Haswell; docs/accuracy.md).
# RTOLS: rodas5p tolerances, each "rtol" (atol = rtol/100) or "rtol:atol". CK_ATOLS: Cash-Karp absolute tolerances (the paper's is 7.8125e-7 in
# units of L; looser ones show whether the explicit method gets cheaper when less accuracy is asked for: at its
# stability limit it does not; "" runs none). Writes $OUT/log.txt (orbitevolve's Done lines and /usr/bin/time) and
# $OUT/errors.txt (bench/map_error.py per run). RODAS_OPTS: more orbitevolve options for the rodas5p runs only.
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -uo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
REF=${REF:?set REF to a reference run of the default scene at N = 256, one period}
BIN=${BIN:-$here/build} OUT=${OUT:-ck-ratio} REPEATS=${REPEATS:-2}
RTOLS=${RTOLS:-1e-9} CK_ATOLS=${CK_ATOLS-7.8125e-7}
mkdir -p "$OUT"
log=$OUT/log.txt
echo "# $(date -u +%FT%TZ) $(git -C "$here" rev-parse --short HEAD) $(uname -n) $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2), BIN=$BIN, OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-unset}, RODAS_OPTS=${RODAS_OPTS:-}" >> "$log"
per() { # per NAME ARGS...
  local name=$1; shift
  /usr/bin/time -f "$name wall %e user %U" "$BIN"/orbitevolve -N 256 -periods 1 "$@" -o "$OUT/$name.h5" -o_overwrite 2>&1 | grep -E "wall|^Done" >> "$log"
}
rodas() { # rodas FIRST LAST: repeats FIRST..LAST of every rtol
  for k in $(seq "$1" "$2"); do
    for ra in $RTOLS; do
      local r=${ra%%:*} a=${ra#*:}
      [ "$a" = "$ra" ] && a=$(awk -v r="$r" 'BEGIN{printf "%g", r/100}')
      # shellcheck disable=SC2086
      per "rodas5p_${r}_${a}_$k" -integ_ts_rtol "$r" -integ_ts_atol "$a" ${RODAS_OPTS:-}
    done
  done
}
rodas 1 "$REPEATS"
for a in $CK_ATOLS; do per "cashkarp_$a" -options_file "$here/options/paper-cashkarp.opts" -integ_ts_atol "$a"; done
rodas $((REPEATS + 1)) $((2 * REPEATS))
cat "$log"
shopt -s nullglob # CK_ATOLS="" runs no Cash-Karp: no cashkarp_*.h5
for f in "$OUT"/rodas5p_*.h5 "$OUT"/cashkarp_*.h5; do echo "$(basename "$f"): $(/usr/bin/python3 "$here/bench/map_error.py" "$f" "$REF")"; done | tee "$OUT/errors.txt"
