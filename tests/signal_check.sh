#!/usr/bin/env bash
# signal_check.sh CASE BINDIR: SIGINT/SIGTERM during a run save what the run has and exit 128 + signal.
#   orbitfind   signal after Newton's first iteration: the best iterate goes to <out>.best.h5 (read back with
#               orbitevolve -init file:), the message names the signal; SIGINT exits 130, SIGTERM 143
#   orbitcont   SIGTERM after point 2: the branch file holds every point done (its last row reads back, the next is
#               out of range) and the message says how many
#   orbitsweep  SIGINT in period 3 or later: the point file is saved as partial and a rerun continues it to the end
set -u
case=$1; bin=$2
work=$(mktemp -d "${TMPDIR:-/tmp}/signal_check.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
fail=0

# start LOG PATTERN SIGNAL -- PROGRAM ARGS: runs it in the background, sends SIGNAL once LOG matches PATTERN (within
# 60 s), waits; RC is its exit code
start() {
  local log=$1 pat=$2 sig=$3 pid; shift 4
  "$@" > "$log" 2>&1 &
  pid=$!
  for _ in $(seq 1 240); do grep -qE -- "$pat" "$log" && break; sleep 0.25; done
  grep -qE -- "$pat" "$log" || echo "FAIL: '$pat' never appeared in $log"
  kill -"$sig" "$pid"
  wait "$pid"; RC=$?
  sed "s/^/  [$log] /" "$log" | grep -v "KSP Residual" | tail -6
}
want() { [ "$1" -eq "$2" ] || { echo "FAIL $3: exit $1, expected $2"; fail=1; }; }
has() { grep -qF -- "$2" "$1" || { echo "FAIL: $1 lacks: $2"; fail=1; }; }

case $case in
orbitfind)
  for sig in INT TERM; do
    start find_$sig.log "^ *1 SNES Function norm" $sig -- "$bin/orbitfind" -N 64 -mu 8.4e5 -orbit_guess evolve:3 -stab 0 \
      -snes_monitor -o find_$sig.h5
    want $RC $([ $sig = INT ] && echo 130 || echo 143) orbitfind_$sig
    has find_$sig.log "orbitfind: interrupted by SIG$sig after "
    has find_$sig.log "best iterate written to find_$sig.h5.best.h5"
    "$bin/orbitevolve" -N 64 -mu 8.4e5 -periods 1 -strobe 1 -quiet -init file:find_$sig.h5.best.h5 -o rb_$sig.h5 ||
      { echo "FAIL: find_$sig.h5.best.h5 does not read back"; fail=1; }
  done
  ;;
orbitcont)
  start cont.log "^  cont +2 " TERM -- "$bin/orbitcont" -N 8 -mu 1e5 -orbit_guess straight -orbit_space curvature -cont_mu_max 1e7 -cont_ds_max 0.02 \
    -cont_monitor -o cont.h5
  want $RC 143 orbitcont
  n=$(sed -n 's/.*interrupted by SIGTERM: cont.h5 holds the branch.s \([0-9]*\) points so far.*/\1/p' cont.log)
  if [ -z "$n" ] || [ "$n" -lt 3 ]; then echo "FAIL: no 'holds the branch's n points' message with n >= 3"; fail=1; else
    "$bin/orbitevolve" -N 8 -periods 1 -quiet -init file:cont.h5:$((n - 1)) -o rb.h5 > /dev/null 2>&1 ||
      { echo "FAIL: row $((n - 1)) of cont.h5 does not read back"; fail=1; }
    "$bin/orbitevolve" -N 8 -periods 1 -quiet -init file:cont.h5:$n -o rb2.h5 2>&1 | grep -qF "snapshot $n out of range [-$n, $n)" ||
      { echo "FAIL: cont.h5 has more than $n points"; fail=1; }
    echo "orbitcont: cont.h5 holds $n points, as the message says"
  fi
  ;;
orbitsweep)
  args=(-N 24 -sweep_points 1e5,1 -sweep_periods 600 -sweep_strobe 2 -sweep_dir sw.d)
  start sweep.log "period ([3-9]|[1-9][0-9]) of 600" INT -- "$bin/orbitsweep" "${args[@]}" -progress
  want $RC 130 orbitsweep
  has sweep.log "orbitsweep: error: interrupted by SIGINT: point 0 (mu 100000., sigma 1.) saved as partial at period "
  "$bin/orbitsweep" "${args[@]}" > rerun.log 2>&1 || { echo "FAIL: the rerun failed"; fail=1; }
  sed 's/^/  [rerun] /' rerun.log | grep "point 0"
  has rerun.log "orbitsweep[0]: point 0 (mu 100000., sigma 1.): continuing from period "
  has rerun.log "orbitsweep[0]: point 0 (mu 100000., sigma 1.): 600 periods"
  ;;
*) echo "signal_check.sh: unknown case $case"; exit 2 ;;
esac
[ $fail -eq 0 ] && echo "signal_check $case: OK"
exit $fail
