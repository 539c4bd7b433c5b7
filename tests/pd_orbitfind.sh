#!/usr/bin/env bash
# pd_orbitfind.sh ORBITFIND BRANCH.h5 K [OPTIONS...]: point K of BRANCH.h5 is a period-2 orbit from orbitcont's
# period-doubling switch (legs 2: the period-1 map applied twice). orbitfind confirms it independently: at the point's
# mu, with -p 2 -orbit_legs 2 and the point as guess, Newton must converge in at most 1 iteration and report minimal
# period 2 (re-integrated); with -orbit_legs 1 (two periods integrated with one restart, another map in curvature
# unknowns) the same guess must start from a residual at least 100x larger. OPTIONS go to both runs.
# Needs /usr/bin/python3 with h5py (the point's mu and legs): exits 77 (skipped) without it.
set -u
prog=$1 file=$2 k=$3; shift 3
opts=("$@")
here=$(cd "$(dirname "$0")" && pwd)
py=/usr/bin/python3
[ -x $py ] && $py -c "import h5py" 2> /dev/null || { echo "pd_orbitfind: SKIP: no $py with h5py"; exit 77; }
read -r mu period legs < <($py -c "
import h5py; P = h5py.File('$file', 'r')['/branch/points'][...]
print('%.17g %d %d' % (P[$k, 3], P[$k, 1], P[$k, 13]))") || { echo "pd_orbitfind: FAIL: cannot read point $k of $file"; exit 1; }
echo "point $k of $file: mu $mu, period $period, legs $legs"
[ "$period" = 2 ] && [ "$legs" = 2 ] || { echo "pd_orbitfind: FAIL: point $k is not on a period-2 branch of legs 2"; exit 1; }
status=0
first() { sed -n 's/.*residual history |F^p(x) - x|: \([^ ]*\).*/\1/p' "$1" | head -n 1; }
run() { # run LEGS LOG
  "$here/run_checked.sh" "$prog" -p 2 -orbit_legs "$1" -mu "$mu" -orbit_guess "file:$file:$k" -orbit_adapt_tol 0 -stab 0 -o "pd_orbitfind_$1.h5" -o_overwrite "${opts[@]}" > "$2" 2>&1
}
run 2 legs2.log; rc2=$?
run 1 legs1.log "${@}"
grep -E "CONVERGED|residual history|NOTE" legs2.log legs1.log
[ $rc2 -eq 0 ] || { echo "pd_orbitfind: FAIL: orbitfind -orbit_legs 2 exit code $rc2"; status=1; }
grep -qE "^  CONVERGED( TO A RESET-MAP FIXED POINT)?: .* after [01] Newton" legs2.log || { echo "pd_orbitfind: FAIL: -orbit_legs 2 did not converge in <= 1 Newton iteration"; status=1; }
grep -q "NOTE: this orbit has period 1" legs2.log && { echo "pd_orbitfind: FAIL: -orbit_legs 2 found a period-1 orbit"; status=1; }
r2=$(first legs2.log) r1=$(first legs1.log)
echo "first residuals: legs 2 $r2, legs 1 $r1"
awk -v a="$r1" -v b="$r2" 'BEGIN { exit !(a != "" && b != "" && a + 0 >= 100 * b) }' || { echo "pd_orbitfind: FAIL: the legs-1 residual is not >= 100x the legs-2 one"; status=1; }
[ $status -eq 0 ] && echo "pd_orbitfind: OK"
exit $status
