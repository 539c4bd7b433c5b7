#!/usr/bin/env bash
# malloc_dump_check.sh BINDIR: each program, on a normal run, a failed solve or point, and an output refused before
# any work, ends with no PETSc allocation left: -malloc_dump prints one "[ 0] <n> bytes <function>() at <file>"
# line per block still allocated.
set -u
bin=$1
work=$(mktemp -d "${TMPDIR:-/tmp}/malloc_dump.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
fail=0
check() { # check NAME -- PROGRAM ARGS
  local name=$1; shift 2
  "$@" -malloc_dump > out.txt 2>&1
  if grep -qE '^\[ *[0-9]+\] [0-9]+ bytes ' out.txt; then
    echo "FAIL $name: PETSc memory left at the end:"; grep -E '^\[ *[0-9]+\] [0-9]+ bytes ' out.txt | head -5; fail=1
  else echo "$name: nothing left"; fi
}
check orbitfind -- "$bin/orbitfind" -N 8 -mu 1e5 -quiet -o f.h5
check orbitfind_best -- "$bin/orbitfind" -N 8 -mu 1e5 -stab 0 -snes_max_it 1 -quiet -o g.h5
check orbitcont -- "$bin/orbitcont" -N 8 -mu 1e5 -orbit_guess straight -cont_mu_max 1.2e5 -quiet -o c.h5
check orbitevolve -- "$bin/orbitevolve" -N 8 -periods 2 -strobe 3 -quiet -o e.h5
check orbitevolve_restart -- "$bin/orbitevolve" -N 8 -periods 1 -quiet -init file:e.h5 -o e2.h5
check orbitevolve_tracers -- "$bin/orbitevolve" -N 8 -periods 2 -quiet -tracers_circles 1 -tracers_per_circle 4 -o t.h5
check orbitsweep -- "$bin/orbitsweep" -N 8 -sweep_points 1e5,1 -sweep_periods 3 -sweep_strobe 1 -sweep_dir sw.d -quiet
check orbitsweep_rerun -- "$bin/orbitsweep" -N 8 -sweep_points 1e5,1 -sweep_periods 3 -sweep_strobe 1 -sweep_dir sw.d -quiet
check orbitsweep_failed_point -- "$bin/orbitsweep" -N 8 -sweep_points 1e5,1 -sweep_periods 3 -sweep_strobe 1 -sweep_dir swf.d -quiet -integ_ts_max_steps 10
# error exits: only the output checks, which run before any object is built, end with nothing left; an error after
# set-up has begun leaves its objects to the process's end (docs/testing.md, "PETSc's -malloc_dump")
check orbitfind_err_output -- "$bin/orbitfind" -N 8 -quiet -o nodir/f.h5
check orbitcont_err_output -- "$bin/orbitcont" -N 8 -orbit_guess straight -quiet -o nodir/c.h5
[ $fail -eq 0 ] && echo "malloc_dump_check: OK"
exit $fail
