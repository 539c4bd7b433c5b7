#!/usr/bin/env bash
# malloc_dump_check.sh BINDIR: each program ends with no PETSc allocation left, on a normal run, a failed solve or
# point, and on error exits: an output refused before any work, a bad option value (read before and after set-up has
# begun), an unreadable input file of -orbit_guess, -init and -cont_restart (not HDF5, truncated, a missing dataset,
# another N), files of another run (tracers, a sweep directory) and a run stopped by SIGTERM. -malloc_dump prints
# one "[ 0] <n> bytes <function>() at <file>" line per block still allocated. The files with a dataset removed need
# /usr/bin/python3 with h5py (skipped without it).
set -u
bin=$1
work=$(mktemp -d "${TMPDIR:-/tmp}/malloc_dump.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
fail=0
dump='^\[ *[0-9]+\] [0-9]+ bytes '
check() { # check NAME -- PROGRAM ARGS
  local name=$1; shift 2
  "$@" -malloc_dump > out.txt 2>&1
  if grep -qE "$dump" out.txt; then
    echo "FAIL $name: PETSc memory left at the end:"; grep -E "$dump" out.txt | head -5; fail=1
  else echo "$name: nothing left"; fi
}
check_err() { # check_err NAME MESSAGE -- PROGRAM ARGS: an error exit with MESSAGE (fixed string) and nothing left
  local name=$1 msg=$2 rc; shift 3
  "$@" -malloc_dump > out.txt 2>&1; rc=$?
  if [ $rc -eq 0 ] || ! grep -qF -- "$msg" out.txt; then
    echo "FAIL $name: expected an error exit with: $msg (exit $rc)"; head -3 out.txt; fail=1
  elif grep -qE "$dump" out.txt; then
    echo "FAIL $name: PETSc memory left at the error exit:"; grep -E "$dump" out.txt | head -5; fail=1
  else echo "$name: error exit, nothing left"; fi
}
check orbitfind -- "$bin/orbitfind" -N 8 -mu 1e5 -quiet -o f.h5
check orbitfind_best -- "$bin/orbitfind" -N 8 -mu 1e5 -stab 0 -snes_max_it 1 -quiet -o g.h5
check orbitcont -- "$bin/orbitcont" -N 8 -mu 1e5 -orbit_guess straight -cont_mu_max 1.2e5 -quiet -o c.h5
check orbitevolve -- "$bin/orbitevolve" -N 8 -periods 2 -strobe 3 -quiet -o e.h5
check orbitevolve_restart -- "$bin/orbitevolve" -N 8 -periods 1 -quiet -init file:e.h5 -o e2.h5
check orbitevolve_tracers -- "$bin/orbitevolve" -N 8 -periods 2 -quiet -tracers_circles 1 -tracers_per_circle 4 -o t.h5
check orbitsweep -- "$bin/orbitsweep" -N 8 -sweep_points 1e5,1 -sweep_periods 3 -sweep_strobe 1 -sweep_dir sw.d -quiet
check orbitsweep_rerun -- \
  "$bin/orbitsweep" -N 8 -sweep_points 1e5,1 -sweep_periods 3 -sweep_strobe 1 -sweep_dir sw.d -quiet
check orbitsweep_failed_point -- \
  "$bin/orbitsweep" -N 8 -sweep_points 1e5,1 -sweep_periods 3 -sweep_strobe 1 -sweep_dir swf.d -quiet \
  -integ_ts_max_steps 10

# error exits. The fixtures: a trajectory (e.h5, above), a branch in curvature space, a file of none of the kinds
# the readers take (the sweep's summary), a text file and truncated copies
"$bin/orbitcont" -N 8 -mu 1e5 -orbit_guess straight -orbit_space curvature -cont_mu_max 1.2e5 -quiet -o b.h5 \
  > /dev/null 2>&1 || { echo "FAIL: branch fixture"; exit 1; }
[ -f e.h5 ] && [ -f sw.d/summary.h5 ] || { echo "FAIL: fixtures e.h5, sw.d/summary.h5 missing"; exit 1; }
echo "this is not an HDF5 file" > junk.h5
head -c $(($(stat -c %s e.h5) / 2)) e.h5 > te.h5
head -c $(($(stat -c %s b.h5) / 2)) b.h5 > tb.h5
other=sw.d/summary.h5
check_err orbitfind_err_output "-o nodir/f.h5" -- "$bin/orbitfind" -N 8 -quiet -o nodir/f.h5
check_err orbitcont_err_output "-o nodir/c.h5" -- "$bin/orbitcont" -N 8 -orbit_guess straight -quiet -o nodir/c.h5
check_err orbitevolve_err_output "-o nodir/e.h5" -- "$bin/orbitevolve" -N 8 -quiet -o nodir/e.h5
# bad option values: in a program's own block, in an object's block, checked after the blocks, after set-up
check_err orbitfind_err_p "-p 0: the period must be" -- "$bin/orbitfind" -N 8 -p 0 -quiet
check_err orbitfind_err_choice "Unknown option bogus for -orbit_space" -- \
  "$bin/orbitfind" -N 8 -orbit_space bogus -quiet
check_err orbitfind_err_no_value "-orbit_rtol: needs a value" -- "$bin/orbitfind" -N 8 -orbit_rtol -quiet
check_err orbitfind_err_guess "-orbit_guess bogus: must be" -- "$bin/orbitfind" -N 8 -orbit_guess bogus -quiet
check_err orbitcont_err_ds "-cont_ds -1." -- "$bin/orbitcont" -N 8 -orbit_guess straight -cont_ds -1 -quiet -o x.h5
check_err orbitcont_err_count "-N 99999999999: out of range" -- \
  "$bin/orbitcont" -N 99999999999 -orbit_guess straight -quiet -o x.h5
check_err orbitevolve_err_N "-N 2:" -- "$bin/orbitevolve" -N 2 -quiet -o x.h5
check_err orbitevolve_err_flow "Unknown option bogus for -flow" -- "$bin/orbitevolve" -N 8 -flow bogus -quiet -o x.h5
check_err orbitevolve_err_dt0 "-integ_dt0 0.: must be" -- "$bin/orbitevolve" -N 8 -integ_dt0 0 -quiet -o x.h5
check_err orbitfind_err_legs "-orbit_legs 3: must be" -- "$bin/orbitfind" -N 8 -p 2 -orbit_legs 3 -quiet
check_err orbitfind_err_jacobian "-orbit_jacobian tangent: the tangent" -- \
  "$bin/orbitfind" -N 8 -integ_ts_type rk -orbit_jacobian tangent -quiet
check_err orbitfind_err_stab_tangent "-stab_tangent: the tangent" -- \
  "$bin/orbitfind" -N 8 -integ_ts_type rk -stab_tangent 1 -quiet
check_err orbitcont_err_switch_ds "-cont_switch_ds -1.: must be" -- \
  "$bin/orbitcont" -N 8 -orbit_guess straight -cont_switch_ds -1 -quiet -o x.h5
check_err orbitevolve_err_tracers "-tracers_circles -1:" -- \
  "$bin/orbitevolve" -N 8 -tracers_circles -1 -quiet -o x.h5
check_err orbitsweep_err_range "-sweep_mu_range" -- \
  "$bin/orbitsweep" -N 8 -sweep_mu_range 1e6,1e5,3 -sweep_sigma 1 -sweep_dir x.d -quiet
check_err orbitsweep_err_N "-N 2:" -- "$bin/orbitsweep" -N 2 -sweep_points 1e5,1 -sweep_dir x.d -quiet
check_err orbitsweep_err_batch "-integ_frame corotating: an ensemble" -- \
  "$bin/orbitsweep" -N 8 -sweep_batch 2 -integ_frame corotating -sweep_points 1e5,1,2e5,1 -sweep_dir x.d -quiet
# unreadable inputs
for c in "junk|junk.h5|not an HDF5 file" "trunc|te.h5|a damaged or truncated HDF5 file" \
  "other|$other|none of /orbit, /trajectory, /branch found" "N|e.h5|has N = 8, dim = 2 but this run has -N 16"; do
  IFS='|' read -r tag file msg <<< "$c"
  n=8; [ "$tag" = N ] && n=16
  check_err "orbitfind_err_guess_$tag" "-orbit_guess: $file" -- "$bin/orbitfind" -N $n -orbit_guess "file:$file" -quiet
  grep -qF -- "$msg" out.txt || { echo "FAIL orbitfind_err_guess_$tag: not the message: $msg"; fail=1; }
  check_err "orbitevolve_err_init_$tag" "-init: $file" -- "$bin/orbitevolve" -N $n -init "file:$file" -quiet -o x.h5
  grep -qF -- "$msg" out.txt || { echo "FAIL orbitevolve_err_init_$tag: not the message: $msg"; fail=1; }
done
check_err orbitcont_err_restart_junk "-cont_restart: junk.h5: not an HDF5 file" -- \
  "$bin/orbitcont" -N 8 -orbit_space curvature -cont_restart junk.h5:0 -quiet -o x.h5
check_err orbitcont_err_restart_trunc "-cont_restart: tb.h5: a damaged or truncated HDF5 file" -- \
  "$bin/orbitcont" -N 8 -orbit_space curvature -cont_restart tb.h5:0 -quiet -o x.h5
check_err orbitcont_err_restart_nodataset "-cont_restart: e.h5: no dataset /branch/points" -- \
  "$bin/orbitcont" -N 8 -orbit_space curvature -cont_restart e.h5:0 -quiet -o x.h5
check_err orbitcont_err_restart_N "the file's orbits have 6 unknowns, this run 14" -- \
  "$bin/orbitcont" -N 16 -orbit_space curvature -cont_restart b.h5:0 -quiet -o x.h5
check_err orbitcont_err_restart_point "point 7 out of range" -- \
  "$bin/orbitcont" -N 8 -orbit_space curvature -cont_restart b.h5:7 -quiet -o x.h5
check_err orbitfind_err_deflate "-orbit_deflate: junk.h5: not an HDF5 file" -- \
  "$bin/orbitfind" -N 8 -orbit_deflate junk.h5 -quiet
# files of another run: a tracer restart with other tracer options, a sweep directory of another model
check_err orbitevolve_err_init_tracers "t.h5 has 4 tracers but this run has -tracers_circles 2" -- \
  "$bin/orbitevolve" -N 8 -periods 1 -tracers_circles 2 -tracers_per_circle 4 -init file:t.h5 -quiet -o x.h5
check_err orbitsweep_err_model "was computed with K = 16; this run has 8" -- \
  "$bin/orbitsweep" -N 8 -K 8 -sweep_points 1e5,1 -sweep_periods 3 -sweep_strobe 1 -sweep_dir sw.d -quiet
check_err orbitsweep_err_model_batch "was computed with K = 16; this run has 8" -- \
  "$bin/orbitsweep" -N 8 -K 8 -sweep_batch 2 -sweep_points 2e5,1,1e5,1 -sweep_periods 3 -sweep_strobe 1 \
  -sweep_dir sw.d -quiet
if /usr/bin/python3 -c 'import h5py' 2> /dev/null; then
  /usr/bin/python3 - << 'PYEOF' || { echo "FAIL: h5py fixtures"; exit 1; }
import h5py, shutil
for src, obj, dst in (("e.h5", "trajectory/positions", "nopos.h5"), ("b.h5", "branch/x", "nox.h5")):
    shutil.copy(src, dst)
    with h5py.File(dst, "r+") as f:
        del f[obj]
PYEOF
  check_err orbitfind_err_guess_nodataset "-orbit_guess: nopos.h5: no dataset /trajectory/positions" -- \
    "$bin/orbitfind" -N 8 -orbit_guess file:nopos.h5 -quiet
  check_err orbitevolve_err_init_nodataset "-init: nopos.h5: no dataset /trajectory/positions" -- \
    "$bin/orbitevolve" -N 8 -init file:nopos.h5 -quiet -o x.h5
  check_err orbitcont_err_restart_nox "-cont_restart: nox.h5: no dataset /branch/x" -- \
    "$bin/orbitcont" -N 8 -orbit_space curvature -cont_restart nox.h5:1 -quiet -o x.h5
else
  echo "h5py not found: the files with a dataset removed are skipped"
fi
# SIGTERM: the run writes what it has and ends through the error path (exit 143)
"$bin/orbitevolve" -N 8 -periods 1000000 -strobe 1 -progress 0 -quiet -o s.h5 -malloc_dump > out.txt 2>&1 &
pid=$!
for _ in $(seq 100); do ls s.h5* > /dev/null 2>&1 && break; sleep 0.1; done # the stream exists: handlers installed
sleep 0.3
kill -TERM $pid
wait $pid; rc=$?
if [ $rc -ne 143 ] || ! grep -qF "interrupted by SIGTERM" out.txt; then
  echo "FAIL orbitevolve_sigterm: exit $rc, expected 143 and the message of the interruption"; head -3 out.txt; fail=1
elif grep -qE "$dump" out.txt; then
  echo "FAIL orbitevolve_sigterm: PETSc memory left:"; grep -E "$dump" out.txt | head -5; fail=1
else echo "orbitevolve_sigterm: error exit, nothing left"; fi
[ $fail -eq 0 ] && echo "malloc_dump_check: OK"
exit $fail
