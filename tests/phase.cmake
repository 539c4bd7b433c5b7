# Phase classification and parameter sweeps (label phase): the classifier on synthetic sequences (test_phase.c),
# and orbitsweep driver runs at N = 16: 2 ranks == 1 rank bitwise, resume skips and continues, error paths.
orbitfind_unit_test(test_phase LABELS phase TIMEOUT 60)
