#!/bin/bash
# pitchfork_evolve_n256.sh BUNDLE OUT: one device call of two questions at N = 256, sigma = 0.75.
#  1. Is the symmetry-breaking pitchfork of the buckled shape branch at 5.507223e5 super- or subcritical? Free
#     evolution from the symmetric orbits just past it (bench/results/diagram/n256/shape-branch-bp.h5 points 2-4, unstable through one
#     real multiplier 1.0018-1.654), 100 periods each (-checkpoint_interval 30: what the call limit leaves is kept).
#     Supercritical: the state saturates next to the symmetric orbit on a small asymmetric one; subcritical: it leaves.
#     Then tools/branch_symmetry.py's parity of the late states, and tools/evolve_returns.py.
#  2. The period-2 orbit where its free evolution stops being a 2-cycle (bench/results/diagram/p2-evolve-n256.txt: 6.4e5 stays, 6.2e5
#     leaves): orbitfind -p 2 at 6.4e5, 6.3e5 and 6.2e5 from the state evolved 52 periods at 6.4e5
#     (.bundle/ev256-m6.4e5.h5, a copy of that run's file), with its two leading multipliers.
# Run from the repository root; BUNDLE is the device bundle.
#   usage (device): bench/pitchfork_evolve_n256.sh BUNDLE OUT
case "${1:-}" in -h|--help) sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"; exit 0;; esac
B=$1; O=$2; R=$PWD; mkdir -p $O/pf $O/p2
export OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-Haswell} # the kernels of the tests and timings (docs/accuracy.md)
# the points' mu, as the file has them, written out: the device has no h5py to read them there (and -mu needs a
# value)
mus=(0 0 550734.2857266623 555611.6457869835 557728.5694315613)
for k in 2 3 4; do
  mu=${mus[$k]}
  ( timeout 550 $B/run.sh orbitevolve -N 256 -sigma 0.75 -mu $mu -init file:$R/bench/results/diagram/n256/shape-branch-bp.h5:$k -periods 100 -checkpoint_interval 30 -quiet -o $O/pf/bp$k.h5 > $O/pf/bp$k.log 2>&1 ) &
done
for mu in 6.4e5 6.3e5 6.2e5; do
  ( timeout 550 $B/run.sh orbitfind -N 256 -sigma 0.75 -mu $mu -p 2 -orbit_space shape -orbit_guess file:$R/.bundle/ev256-m6.4e5.h5 -stab 1 -stab_eps_nev 2 -stab_eps_ncv 8 -stab_eps_tol 1e-5 -o $O/p2/p2-m$mu.h5 > $O/p2/p2-m$mu.log 2>&1 ) &
done
wait
