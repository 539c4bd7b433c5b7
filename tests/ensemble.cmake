# Ensemble: lock-step integration of filaments of different mu (one alone = the Integrator; per-member error control;
# the emulated device path; error paths)
orbitfind_unit_test(test_ensemble LABELS ensemble TIMEOUT 300)
# the ensemble all on the GPU against the CPU (exit 77 without a device)
add_test(NAME test_ensemble_cuda COMMAND ${OF_RUN} $<TARGET_FILE:test_ensemble> -test_device)
set_tests_properties(test_ensemble_cuda PROPERTIES LABELS "unit;cuda;ensemble" SKIP_RETURN_CODE 77 TIMEOUT 300)
