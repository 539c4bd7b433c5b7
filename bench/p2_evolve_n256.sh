#!/bin/bash
# p2_evolve_n256.sh BUNDLE OUT: the device call that made bench/results/diagram/p2-evolve-n256.txt: free evolution at N = 256 from
# the stable period-2 orbit at 8.4e5 (tests/data/n256/shape-probe-8.4e5.h5) at 14 lower mu, 100 periods each (stopped by the
# call limit after 48-64), and the N = 128 period-2 branch from 6.2e5 down (which made only its start point). Run from
# the repository root; BUNDLE is the device bundle (bench/RESULTS.md, "device bundle"), the N = 128 start orbit is
# bench/orbit_scan.sh's p2-m6.2e5.h5 of the N = 128 scan, copied to .bundle/p2-n128-m6.2e5.h5.
# Then: tools/evolve_returns.py OUT/ev256/m*.h5
#   usage (device): bench/p2_evolve_n256.sh BUNDLE OUT
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
B=$1; O=$2; R=$PWD; mkdir -p $O/ev256 $O/c128
export OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-Haswell} # the kernels of the tests and timings (docs/accuracy.md)
( cd $O/c128 && timeout 545 $B/run.sh orbitcont -N 128 -sigma 0.75 -p 2 -orbit_space shape -mu 6.2e5 -orbit_guess file:$R/.bundle/p2-n128-m6.2e5.h5 \
   -cont_direction -1 -cont_ds 0.03 -cont_ds_max 0.06 -cont_mu_min 3e5 -cont_max_steps 20 -cont_monitor -stab_eps_nev 3 -stab_eps_ncv 12 -stab_eps_tol 1e-6 -o c128.h5 > c128.log 2>&1 ) &
for mu in 8.2e5 8.0e5 7.8e5 7.6e5 7.4e5 7.2e5 7.0e5 6.8e5 6.6e5 6.4e5 6.2e5 6.0e5 5.6e5 5.2e5; do
  ( timeout 545 $B/run.sh orbitevolve -N 256 -sigma 0.75 -mu $mu -init file:$R/tests/data/n256/shape-probe-8.4e5.h5 -periods 100 -checkpoint_interval 30 -quiet -o $O/ev256/m$mu.h5 > $O/ev256/m$mu.log 2>&1 ) &
done
wait
