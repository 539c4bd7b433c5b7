#!/usr/bin/env bash
# signal_check.sh CASE BINDIR: SIGINT/SIGTERM during a run save what the run has and exit 128 + signal.
#   orbitfind   signal after Newton's first iteration: the best iterate goes to <out>.best.h5 (read back with
#               orbitevolve -init file:), the message names the signal; SIGINT exits 130, SIGTERM 143
#   orbitcont   SIGTERM after point 2: the branch file holds every point done (its last row reads back, the next is
#               out of range) and the message says how many
#   orbitcont_newton
#               SIGTERM once the first corrector of an N = 128 period-2 restart has printed its first residual (point 0
#               is out and the signal lands inside Newton, not between points) (without a signal the
#               next point takes over 5 minutes on the 2-core VM: corrector, tangent, Floquet, locating a Neimark-Sacker
#               point): the run stops within the corrector, exit 143 within 60 s (one map evaluation: 1-5 s, more under
#               sanitizers), the message says so and that the file holds its 1 point (which reads back; point 1 is out
#               of range);
#               SIGINT in the Newton iterations of orbitcont's starting orbit: exit 130, the message says no point was
#               computed, and no file is written
#   orbitsweep  SIGINT in period 3 or later: the point file is saved as partial and a rerun continues it to the end
set -u
case=$1; bin=$2
data=$(cd "$(dirname "$0")" && pwd)/data # before the cd below: $0 may be a relative path
work=$(mktemp -d "${TMPDIR:-/tmp}/signal_check.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
fail=0

# start LOG PATTERN SIGNAL -- PROGRAM ARGS: runs it in the background, sends SIGNAL once LOG matches PATTERN (within
# 60 s), waits; RC is its exit code, SIGNALLED and ENDED the times of the signal and of the exit
start() {
  local log=$1 pat=$2 sig=$3 pid; shift 4
  "$@" > "$log" 2>&1 &
  pid=$!
  for _ in $(seq 1 240); do grep -qE -- "$pat" "$log" && break; sleep 0.25; done
  grep -qE -- "$pat" "$log" || echo "FAIL: '$pat' never appeared in $log"
  kill -"$sig" "$pid"
  SIGNALLED=$(date +%s.%N)
  wait "$pid"; RC=$?
  ENDED=$(date +%s.%N)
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
  n=$(sed -n 's/.*interrupted by SIGTERM\( in a Newton iteration or linear solve\)\{0,1\}: cont.h5 holds the branch.s \([0-9]*\) points so far.*/\2/p' cont.log)
  if [ -z "$n" ] || [ "$n" -lt 3 ]; then echo "FAIL: no 'holds the branch's n points' message with n >= 3"; fail=1; else
    "$bin/orbitevolve" -N 8 -periods 1 -quiet -init file:cont.h5:$((n - 1)) -o rb.h5 > /dev/null 2>&1 ||
      { echo "FAIL: row $((n - 1)) of cont.h5 does not read back"; fail=1; }
    "$bin/orbitevolve" -N 8 -periods 1 -quiet -init file:cont.h5:$n -o rb2.h5 2>&1 | grep -qF "snapshot $n out of range [-$n, $n)" ||
      { echo "FAIL: cont.h5 has more than $n points"; fail=1; }
    echo "orbitcont: cont.h5 holds $n points, as the message says"
  fi
  ;;
orbitcont_newton)
  src=$data/p2-n128-ns-cont.h5
  start newton.log "^ *0 SNES Function norm" TERM -- "$bin/orbitcont" -N 128 -sigma 0.75 -p 2 -orbit_space shape -cont_restart "$src":0 -cont_direction -1 \
    -cont_ds 0.1 -cont_max_steps 2 -cont_monitor -cont_snes_monitor -o newton.h5
  want $RC 143 orbitcont_newton
  awk -v s="$SIGNALLED" -v e="$ENDED" 'BEGIN { d = e - s; printf "orbitcont_newton: exit %.2f s after SIGTERM (limit 60)\n", d; exit !(d < 60) }' ||
    { echo "FAIL: orbitcont_newton took too long to stop"; fail=1; }
  has newton.log "orbitcont: error: interrupted by SIGTERM in a Newton iteration or linear solve: newton.h5 holds the branch's 1 points so far (go on with -cont_restart newton.h5:0)"
  grep -q "^  cont +1 " newton.log && { echo "FAIL: a point after the signal"; fail=1; }
  "$bin/orbitevolve" -N 128 -sigma 0.75 -periods 1 -strobe 1 -quiet -init file:newton.h5:0 -o rb.h5 > /dev/null 2>&1 ||
    { echo "FAIL: point 0 of newton.h5 does not read back"; fail=1; }
  "$bin/orbitevolve" -N 128 -sigma 0.75 -periods 1 -quiet -init file:newton.h5:1 -o rb2.h5 2>&1 | grep -qF "snapshot 1 out of range [-1, 1)" ||
    { echo "FAIL: newton.h5 has more than its 1 point"; fail=1; }
  start start.log "^ *1 SNES Function norm" INT -- "$bin/orbitcont" -N 64 -mu 8.4e5 -orbit_guess evolve:3 -snes_monitor -cont_mu_max 9e5 -o start.h5
  want $RC 130 orbitcont_start
  has start.log "orbitcont: error: interrupted by SIGINT in the Newton iterations of the starting orbit (start 0, "
  has start.log "iterations): no branch point yet, start.h5 not written"
  ls start.h5* > /dev/null 2>&1 && { echo "FAIL: start.h5 written"; fail=1; }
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
