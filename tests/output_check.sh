#!/usr/bin/env bash
# output_check.sh CASE BINDIR: the outputs of the four programs when their place cannot take them.
#   nodir     the output's directory is missing: each program stops with the message before any work (no run
#             header), exit non-zero
#   readonly  the output's directory is read-only (a read-only tmpfs in a private mount namespace when root,
#             else chmod 555): the same, with "cannot create files in"
#   exists    the output file exists: orbitfind, orbitcont and orbitevolve refuse it before any work without
#             -o_overwrite; orbitsweep rewrites its own summary on a rerun but refuses a -sweep_o that is no summary
#             (an orbitevolve file); each refused file is left unchanged (md5sum)
#   full      the output's directory is on a full tmpfs (private mount namespace; root only, else skipped): the
#             check passes (a file can be created), the write fails, and the result goes to a fallback file in the
#             working directory whose name the message gives; that file is read back (orbitevolve -init file:);
#             exit code 5 (orbitsweep: 3, its point is missing from the directory). orbitevolve streams its
#             snapshots to the file from the start, so it stops at once with the file system's message
set -u
case=$1; bin=$2
work=$(mktemp -d "${TMPDIR:-/tmp}/output_check.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
fail=0

FIND=(-N 8 -mu 1e5 -stab 0)
CONT=(-N 8 -mu 1e5 -orbit_guess straight -orbit_space curvature -cont_mu_max 1.2e5) # x = 0 is the straight orbit exactly
EVOLVE=(-N 8 -periods 2)
SWEEP=(-N 8 -sweep_points 1e5,1 -sweep_periods 3 -sweep_strobe 1)

# expect NAME RC_WANT ("nz": any non-zero) MESSAGE FORBIDDEN -- PROGRAM ARGS: runs it, checks exit and output
expect() {
  local name=$1 want=$2 msg=$3 forbid=$4; shift 5
  local out rc
  out=$("$@" 2>&1); rc=$?
  printf '%s\n' "$out" | sed "s/^/  [$name] /"
  if [ "$want" = nz ]; then [ $rc -ne 0 ] || { echo "FAIL $name: exit 0, expected non-zero"; fail=1; }
  else [ $rc -eq "$want" ] || { echo "FAIL $name: exit $rc, expected $want"; fail=1; }; fi
  printf '%s\n' "$out" | grep -qF -- "$msg" || { echo "FAIL $name: message not found: $msg"; fail=1; }
  if [ -n "$forbid" ] && printf '%s\n' "$out" | grep -qF -- "$forbid"; then
    echo "FAIL $name: found '$forbid' (the run began before the output was checked)"; fail=1
  fi
  LAST_OUT=$out
}

# the four programs with their output in directory $1; message $2 for -o, $3 for the sweep
refuse_all() {
  local d=$1 msg=$2
  expect orbitfind nz "orbitfind: error: -o $d/f.h5: $msg" "Filament: N =" -- "$bin/orbitfind" "${FIND[@]}" -o "$d/f.h5"
  expect orbitcont nz "orbitcont: error: -o $d/c.h5: $msg" "Filament: N =" -- "$bin/orbitcont" "${CONT[@]}" -o "$d/c.h5"
  expect orbitevolve nz "orbitevolve: error: -o $d/e.h5: $msg" "Filament: N =" -- "$bin/orbitevolve" "${EVOLVE[@]}" -o "$d/e.h5"
  expect orbitsweep_o nz "orbitsweep: error: -sweep_o $d/s.h5: $msg" "orbitsweep: 1 points" -- "$bin/orbitsweep" "${SWEEP[@]}" -sweep_dir sw.d -sweep_o "$d/s.h5"
  ls "$d"/* 2> /dev/null && { echo "FAIL: files left in $d"; fail=1; }
}

# the fallback file named in the last output ("written to X instead") exists and reads back as a state
check_fallback() {
  local name=$1 f
  f=$(printf '%s\n' "$LAST_OUT" | sed -n 's/.*the result was written to \(.*\) instead$/\1/p' | head -1)
  if [ -z "$f" ] || [ ! -s "$f" ]; then echo "FAIL $name: no fallback file named or found ('$f')"; fail=1; return; fi
  if [ "$name" != orbitsweep ]; then
    "$bin/orbitevolve" -N 8 -periods 1 -quiet -init "file:$f" -o "readback_$name.h5" > /dev/null 2>&1 ||
      { echo "FAIL $name: fallback file $f does not read back (orbitevolve -init file:$f)"; fail=1; return; }
  fi
  echo "$name: fallback $f reads back"
}

case $case in
nodir)
  refuse_all nodir "the directory nodir does not exist"
  touch file.txt
  expect orbitsweep nz "orbitsweep: error: -sweep_dir file.txt/sub: cannot create it (Not a directory)" "orbitsweep: 1 points" -- "$bin/orbitsweep" "${SWEEP[@]}" -sweep_dir file.txt/sub
  ;;
exists)
  "$bin/orbitevolve" -N 8 -periods 1 -strobe 2 -quiet -o run.h5 > /dev/null 2>&1 || { echo "FAIL: fixture"; exit 1; }
  sum=$(md5sum run.h5)
  msg="run.h5: the file exists; pass -o_overwrite to replace it"
  expect orbitfind nz "orbitfind: error: -o $msg" "Filament: N =" -- "$bin/orbitfind" "${FIND[@]}" -o run.h5
  expect orbitcont nz "orbitcont: error: -o $msg" "Filament: N =" -- "$bin/orbitcont" "${CONT[@]}" -o run.h5
  expect orbitevolve nz "orbitevolve: error: -o $msg" "Filament: N =" -- "$bin/orbitevolve" "${EVOLVE[@]}" -o run.h5
  expect orbitsweep_o nz "orbitsweep: error: -sweep_o run.h5: the file exists and is not an orbitsweep summary (no /sweep)" \
    "orbitsweep: 1 points" -- "$bin/orbitsweep" "${SWEEP[@]}" -sweep_dir sw.d -sweep_o run.h5
  [ "$(md5sum run.h5)" = "$sum" ] || { echo "FAIL: run.h5 changed"; fail=1; }
  for i in 1 2; do
    "$bin/orbitsweep" "${SWEEP[@]}" -quiet -sweep_dir sw.d -sweep_o sum.h5 > sweep$i.log 2>&1 ||
      { echo "FAIL: orbitsweep run $i with its own summary sum.h5"; cat sweep$i.log; fail=1; }
  done
  ;;
readonly)
  if [ "$(id -u)" = 0 ]; then
    unshare -m true 2> /dev/null || { echo "root without mount namespaces: skipped"; exit 77; }
    mkdir ro
    export -f expect refuse_all; export bin fail
    unshare -m bash -c "mount -t tmpfs -o ro,size=1m tmpfs ro || exit 77
      FIND=(${FIND[*]}); CONT=(${CONT[*]}); EVOLVE=(${EVOLVE[*]}); SWEEP=(${SWEEP[*]})
      refuse_all ro 'cannot create files in ro (Read-only file system)'
      expect orbitsweep nz 'orbitsweep: error: -sweep_dir ro/mu100000_sigma1.h5: cannot create files in ro' 'orbitsweep: 1 points' -- $bin/orbitsweep ${SWEEP[*]} -sweep_dir ro
      exit \$fail"
    rc=$?; [ $rc -eq 77 ] && exit 77; [ $rc -ne 0 ] && fail=1
  else
    mkdir ro && chmod 555 ro
    refuse_all ro "cannot create files in ro (Permission denied)"
  fi
  ;;
full)
  [ "$(id -u)" = 0 ] && unshare -m true 2> /dev/null || { echo "needs root and mount namespaces for a full tmpfs: skipped"; exit 77; }
  mkdir full
  export -f expect check_fallback; export bin
  unshare -m bash -c "mount -t tmpfs -o size=256k tmpfs full || exit 77
    dd if=/dev/zero of=full/filler bs=4k 2> /dev/null
    fail=0
    FIND=(${FIND[*]}); CONT=(${CONT[*]}); EVOLVE=(${EVOLVE[*]}); SWEEP=(${SWEEP[*]})
    expect orbitfind 5 '-o full/f.h5: writing failed (cannot write full/f.h5.tmp.' '' -- $bin/orbitfind \${FIND[@]} -quiet -o full/f.h5; check_fallback orbitfind
    expect orbitcont 5 '-o full/c.h5: writing failed (' '' -- $bin/orbitcont \${CONT[@]} -quiet -o full/c.h5; check_fallback orbitcont
    expect orbitevolve 65 '(No space left on device)' 'Evolving' -- $bin/orbitevolve \${EVOLVE[@]} -o full/e.h5
    expect orbitsweep 3 'writing failed (' '' -- $bin/orbitsweep \${SWEEP[@]} -quiet -sweep_dir full; check_fallback orbitsweep
    ls full
    exit \$fail"
  rc=$?; [ $rc -eq 77 ] && exit 77; [ $rc -ne 0 ] && fail=1
  ;;
*) echo "output_check.sh: unknown case $case"; exit 2 ;;
esac
[ $fail -eq 0 ] && echo "output_check $case: OK"
exit $fail
