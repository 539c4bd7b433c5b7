# Ensemble: lock-step integration of filaments of different mu (one alone = the Integrator; per-member error control;
# the emulated device path; error paths)
orbitfind_unit_test(test_ensemble LABELS ensemble TIMEOUT 300)
