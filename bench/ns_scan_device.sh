#!/usr/bin/env bash
# ns_scan_device.sh BUNDLE OUT newton|check|floquet: issue #7, where the stable period-2 orbits end (a Neimark–Sacker point,
# sigma 0.75), scanned densely on the device host's 16 cores (bench/orbit_scan.sh, one orbitfind per mu), in two calls
# because an N = 256 period-2 orbit with its multipliers takes longer than one call:
#   newton:  N = 256, Newton only (-stab 0) at 6 mu between 7.1e5 and 7.4e5, from the kept orbits at 7.0e5 and 7.6e5
#            (tests/data/n256/p2-orbit-{7.0e5,7.6e5}.h5), into OUT/n256a and OUT/n256b; N = 128, orbit and multipliers at 9 mu between
#            5.8e5 and 6.2e5 from the scan's orbit at 6.2e5 (.bundle/p2-n128-m6.2e5.h5, bench/results/diagram/p2-scan-n128.txt's run),
#            into OUT/n128.
#   floquet: N = 256, the multipliers of the newton call's orbits (the .h5 of its OUT/n256a and n256b, copied to
#            .bundle/n256/), Newton converged at iteration 0, into OUT/n256f.
#   check:   at 6 jobs: N = 128 at 5.975e5, 5.9825e5 (the newton call's interpolated crossing), 5.99e5 and 5.90e5 (the
#            run that call stopped), from .bundle/p2-n128-m6.00e5.h5 (the newton call's orbit), into OUT/n128c; and
#            N = 256 Newton only at 7.15e5 and 7.25e5 from the kept orbits at 7.0e5 and 7.6e5, into OUT/n256c and d.
# Every orbitfind is stopped at the call's end (timeout in PROG). Run from the repository root; BUNDLE is the unpacked
# device bundle (bench/RESULTS.md, "device bundle").
#   usage (device): bench/ns_scan_device.sh BUNDLE OUT newton|check|floquet
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
set -uo pipefail
B=$1 O=$2 what=$3 R=$PWD D=$PWD/.bundle
export OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-Haswell} # the kernels of the tests and timings (docs/accuracy.md)
export PROG="timeout 565 $B/run.sh orbitfind"
case $what in
newton)
  ( OUT=$O/n256a N=256 JOBS=3 GUESS=file:$R/tests/data/n256/p2-orbit-7.0e5.h5 EXTRA="-stab 0 -orbit_adapt_tol 0" \
      bash bench/orbit_scan.sh "7.10e5 7.15e5 7.20e5" > /dev/null 2>&1 ) &
  ( OUT=$O/n256b N=256 JOBS=3 GUESS=file:$R/tests/data/n256/p2-orbit-7.6e5.h5 EXTRA="-stab 0 -orbit_adapt_tol 0" \
      bash bench/orbit_scan.sh "7.25e5 7.30e5 7.40e5" > /dev/null 2>&1 ) &
  ( OUT=$O/n128 N=128 JOBS=9 GUESS=file:$D/p2-n128-m6.2e5.h5 EXTRA="-orbit_adapt_tol 0" \
      bash bench/orbit_scan.sh "5.80e5 5.85e5 5.90e5 5.95e5 6.00e5 6.05e5 6.10e5 6.15e5 6.20e5" > /dev/null 2>&1 ) &
  wait ;;
check)
  ( OUT=$O/n128c N=128 JOBS=4 GUESS=file:$D/p2-n128-m6.00e5.h5 EXTRA="-orbit_adapt_tol 0" \
      bash bench/orbit_scan.sh "5.975e5 5.9825e5 5.99e5 5.90e5" > /dev/null 2>&1 ) &
  ( OUT=$O/n256c N=256 JOBS=1 GUESS=file:$R/tests/data/n256/p2-orbit-7.0e5.h5 EXTRA="-stab 0 -orbit_adapt_tol 0 -snes_monitor" \
      bash bench/orbit_scan.sh "7.15e5" > /dev/null 2>&1 ) &
  ( OUT=$O/n256d N=256 JOBS=1 GUESS=file:$R/tests/data/n256/p2-orbit-7.6e5.h5 EXTRA="-stab 0 -orbit_adapt_tol 0 -snes_monitor" \
      bash bench/orbit_scan.sh "7.25e5" > /dev/null 2>&1 ) &
  wait ;;
floquet)
  OUT=$O/n256f N=256 JOBS=6 GUESS=file:$D/n256/p2-m%MU%.h5 EXTRA="-orbit_adapt_tol 0 -orbit_error_budget 0" \
    STAB="-stab_eps_nev 3 -stab_eps_ncv 12 -stab_eps_tol 1e-5" bash bench/orbit_scan.sh "7.10e5 7.15e5 7.20e5 7.25e5 7.30e5 7.40e5" ;;
*) echo "ns_scan_device.sh: newton, check or floquet" >&2; exit 2 ;;
esac
