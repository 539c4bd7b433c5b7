#!/usr/bin/env bash
# ck_ratio.sh: issue #2's comparison at N = 256, one period, rodas5p at rtol 1e-9 atol 1e-11 (bench/period.py's
# setting) against the paper's Cash-Karp (options/paper-cashkarp.opts), both timed the same way and compared with one
# reference; the rodas5p runs come before and after the (long) Cash-Karp run so that a load change shows.
#   usage: REF=<reference.h5, e.g. period.py's rodasp 1e-13 run> [BIN=build] [OUT=ck-ratio] [REPEATS=2] bench/ck_ratio.sh
# Writes $OUT/log.txt (orbitevolve's Done lines and /usr/bin/time) and $OUT/errors.txt (bench/map_error.py per run).
set -uo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
REF=${REF:?set REF to a reference run of the default scene at N = 256, one period}
BIN=${BIN:-$here/build} OUT=${OUT:-ck-ratio} REPEATS=${REPEATS:-2}
mkdir -p "$OUT"
log=$OUT/log.txt
echo "# $(date -u +%FT%TZ) $(git -C "$here" rev-parse --short HEAD) $(uname -n) $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2), BIN=$BIN" > "$log"
per() { # per NAME ARGS...
  local name=$1; shift
  /usr/bin/time -f "$name wall %e user %U" "$BIN"/orbitevolve -N 256 -periods 1 "$@" -o "$OUT/$name.h5" -o_overwrite 2>&1 | grep -E "wall|^Done" >> "$log"
}
for k in $(seq 1 "$REPEATS"); do per rodas5p_$k -integ_ts_rtol 1e-9 -integ_ts_atol 1e-11; done
per cashkarp -options_file "$here/options/paper-cashkarp.opts"
for k in $(seq $((REPEATS + 1)) $((2 * REPEATS))); do per rodas5p_$k -integ_ts_rtol 1e-9 -integ_ts_atol 1e-11; done
cat "$log"
for f in "$OUT"/rodas5p_*.h5 "$OUT"/cashkarp.h5; do /usr/bin/python3 "$here/bench/map_error.py" "$f" "$REF"; done | tee "$OUT/errors.txt"
