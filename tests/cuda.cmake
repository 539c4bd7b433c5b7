# CUDA backend: CPU vs GPU right-hand sides to 1e-12 (exit 77 = skipped without a device), and the error of
# -mobility_type cuda in a build or on a machine without CUDA.
orbitfind_unit_test(test_cuda LABELS cuda)
add_test(NAME test_cuda_error_path COMMAND ${OF_RUN} $<TARGET_FILE:test_cuda> -error_path)
set_tests_properties(test_cuda_error_path PROPERTIES LABELS "unit;cuda" SKIP_RETURN_CODE 77 TIMEOUT 60)
orbitfind_unit_test(test_cuda_map LABELS cuda)
# the implicit step's matrix (cuda/ofcuda_step.cu) with the kernels' own code run on the host: runs without a GPU
if(ORBITFIND_HAVE_CUDA)
  add_test(NAME test_cuda_step_host COMMAND ${OF_RUN} $<TARGET_FILE:test_cuda> -step_host -sizes 3,7,64,256)
  set_tests_properties(test_cuda_step_host PROPERTIES LABELS "unit;cuda" TIMEOUT 300)
  # and the integrator's path through it (PCSHELL, refactoring, the frozen TS) with LAPACK in place of cuSOLVER
  add_test(NAME test_cuda_step_emulated COMMAND ${OF_RUN} $<TARGET_FILE:test_cuda_map> -test_emulate -test_N 32 -test_tol 1e-8)
  set_tests_properties(test_cuda_step_emulated PROPERTIES LABELS "unit;cuda" TIMEOUT 300)
endif()
