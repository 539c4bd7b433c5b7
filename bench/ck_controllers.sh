#!/usr/bin/env bash
# ck_controllers.sh: issue #2, whether the step-size controller, rather than the method, is what limits rodas5p at
# Cash-Karp's error: one period at N = 256 from the default start with TSADAPTBASIC at safety 0.8 / 0.9 (default) /
# 1.0, TSADAPTDSP (PI42, H211PI) and the max norm instead of the RMS norm, each at a few absolute tolerances (rtol
# 1e-12: the error control in units of L, see RESULTS.md); steps and map error against REF. Two runs at a time (steps
# and errors are exact; the walls printed are those of a shared machine).
#   usage: REF=<reference.h5, e.g. period.py's rodasp 1e-13 run> [BIN=build] [OUT=ck-controllers] bench/ck_controllers.sh
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -uo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
REF=${REF:?set REF to a reference run of the default scene at N = 256, one period}
BIN=${BIN:-$here/build} OUT=${OUT:-ck-controllers}
mkdir -p "$OUT"
run() { # run NAME ARGS...: one line "NAME: wall steps (rejected) map error"
  local n=$1; shift
  local d; d=$("$BIN"/orbitevolve -N 256 -periods 1 -integ_ts_rtol 1e-12 "$@" -o "$OUT/$n.h5" -o_overwrite 2>&1 | grep '^Done' | sed 's/Done: //;s/wall, //;s/,.*//')
  echo "$n: $d $(/usr/bin/python3 "$here/bench/map_error.py" "$OUT/$n.h5" "$REF" | sed 's/.*map error/map error/;s/(max.*//')"
}
echo "# $(date -u +%FT%TZ) $(git -C "$here" rev-parse --short HEAD) BIN=$BIN"
for a in 5e-10 1e-9; do
  run "dsp-PI42-$a" -integ_ts_atol "$a" -integ_ts_adapt_type dsp -integ_ts_adapt_dsp_filter PI42 &
  run "dsp-H211PI-$a" -integ_ts_atol "$a" -integ_ts_adapt_type dsp -integ_ts_adapt_dsp_filter H211PI; wait
  run "basic-safety1.0-$a" -integ_ts_atol "$a" -integ_ts_adapt_safety 1.0 &
  run "basic-safety0.8-$a" -integ_ts_atol "$a" -integ_ts_adapt_safety 0.8; wait
done
run basic-1e-9 -integ_ts_atol 1e-9 &
run basic-maxnorm-2e-9 -integ_ts_atol 2e-9 -integ_ts_adapt_wnormtype infinity; wait
run basic-maxnorm-4e-9 -integ_ts_atol 4e-9 -integ_ts_adapt_wnormtype infinity &
run basic-maxnorm-8e-9 -integ_ts_atol 8e-9 -integ_ts_adapt_wnormtype infinity; wait
