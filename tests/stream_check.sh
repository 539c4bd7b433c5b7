#!/usr/bin/env bash
# stream_check.sh BINDIR [SEED]: orbitevolve's streamed output survives a kill. An uninterrupted run A (N = 16,
# 300 periods x 10 snapshots, 2.6 s); a run B killed with SIGKILL at a random time (0.4 .. 1.8 s after its header
# line) with a flush every 0.1 s; then:
#   - B's file opens and holds r >= 1 rows, bitwise equal to A's first r rows (time, positions, curvature);
#   - C = a restart from B's last row (-init file:B.h5) reproduces A's rows r-1 .. end bitwise;
#   - SIGTERM instead of SIGKILL: the run flushes, says how far it got and exits 143.
# Rows are compared as h5dump text with 17 significant digits (exact for doubles). Needs h5dump (else skipped).
set -u
bin=$1; seed=${2:-$RANDOM}
command -v h5dump > /dev/null || { echo "h5dump not found: skipped"; exit 77; }
work=$(mktemp -d "${TMPDIR:-/tmp}/stream_check.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
fail=0
RUNV=(-N 16 -periods 300 -strobe 10) # with its header (the delays count from it)
RUN=("${RUNV[@]}" -quiet)

# the delays count from the run's header line, past the start (MPI, setup), which takes seconds under load or sanitizers
waitrun() { for _ in $(seq 1 600); do grep -q "^Evolving" "$1" && return; sleep 0.05; done; echo "FAIL: no header in $1"; }
rows() { h5dump -a /trajectory/time/rows "$1" 2> /dev/null | sed -n 's/^ *(0): \([0-9]*\)$/\1/p'; }
# dump FILE DATASET FIRST COUNT COLS...: the rows as text
dump() {
  local f=$1 d=$2 first=$3 cnt=$4; shift 4
  local s="$first" c="$cnt"
  for x in "$@"; do s="$s,0"; c="$c,$x"; done
  h5dump -d "$d" -s "$s" -c "$c" -m %.17g -y -w 0 -o "$f.$(basename "$d").$first.txt" "$f" > /dev/null 2>&1 || echo "h5dump failed"
  cat "$f.$(basename "$d").$first.txt"
}
same() { # same NAME FILE1 FIRST1 FILE2 FIRST2 COUNT
  local ok=1
  for spec in "/trajectory/time 1" "/trajectory/positions 16 2" "/trajectory/curvature 14"; do
    set -- $spec
    local d=$1; shift
    local x y
    x=$(dump "$A2" "$d" "$F1" "$CNT" "$@"); y=$(dump "$B2" "$d" "$F2" "$CNT" "$@")
    [ -n "$x" ] && [ "$x" = "$y" ] || { echo "FAIL $NAME: $d differs or is empty"; ok=0; fail=1; }
  done
  [ $ok = 1 ] && echo "$NAME: $CNT rows bitwise equal ($A2 from $F1, $B2 from $F2)"
}

"$bin/orbitevolve" "${RUN[@]}" -o A.h5 || { echo "FAIL: run A"; exit 1; }
total=$(rows A.h5)
[ "$total" = 3001 ] || { echo "FAIL: A has $total rows, expected 3001"; fail=1; }

delay=$(awk -v s="$seed" 'BEGIN { srand(s); printf "%.2f", 0.4 + 1.4 * rand() }')
echo "seed $seed: SIGKILL after $delay s"
"$bin/orbitevolve" "${RUNV[@]}" -checkpoint_interval 0.1 -o B.h5 > B.log 2>&1 &
pid=$!
waitrun B.log
sleep "$delay"
kill -KILL $pid
wait $pid 2> /dev/null
r=$(rows B.h5)
if [ -z "$r" ] || [ "$r" -lt 1 ]; then echo "FAIL: B.h5 unreadable or empty after the kill (rows '$r')"; exit 1; fi
echo "B.h5: $r rows after the kill"
[ "$r" -lt 3001 ] || echo "note: the kill came after the run's end"
NAME=killed A2=A.h5 F1=0 B2=B.h5 F2=0 CNT=$r same

# restart from B's last row: snapshots r-1 .. ; enough periods to reach A's end
left=$((3001 - r))
per=$(( (left + 9) / 10 )); [ $per -lt 1 ] && per=1
"$bin/orbitevolve" -N 16 -periods $per -strobe 10 -quiet -init file:B.h5 -o C.h5 || { echo "FAIL: restart C"; exit 1; }
NAME=restart A2=A.h5 F1=$((r - 1)) B2=C.h5 F2=0 CNT=$((left + 1)) same

# SIGTERM: a flush and a message, exit 143
"$bin/orbitevolve" "${RUNV[@]}" -o D.h5 > D.log 2>&1 &
pid=$!
waitrun D.log
sleep 0.3
kill -TERM $pid
wait $pid; rc=$?
cat D.log
[ $rc -eq 143 ] || { echo "FAIL: SIGTERM exit $rc, expected 143"; fail=1; }
rd=$(rows D.h5)
grep -qF "orbitevolve: error: interrupted by SIGTERM at t = " D.log || { echo "FAIL: no SIGTERM message"; fail=1; }
grep -qF "D.h5 holds snapshots 0 .. $((rd - 1)) (go on with -init file:D.h5)" D.log || { echo "FAIL: the message does not give D.h5's $rd rows"; fail=1; }
[ $fail -eq 0 ] && echo "stream_check: OK"
exit $fail
