# The tangent of the map (src/tangent.c) against central frozen differences
orbitfind_unit_test(test_tangent LABELS orbit TIMEOUT 900)
# The analytic Jacobian products against the dense Jacobians and central differences
orbitfind_unit_test(test_jvp LABELS orbit)
# The block tangent on the device step's object against the CPU's: emulated on the host (CI), and on a GPU (skipped
# without one)
orbitfind_unit_test(test_tangent_device LABELS "orbit;cuda")
if(ORBITFIND_HAVE_CUDA)
  add_test(NAME test_tangent_device_emulated COMMAND ${OF_RUN} $<TARGET_FILE:test_tangent_device> -test_emulate)
  set_tests_properties(test_tangent_device_emulated PROPERTIES LABELS "unit;orbit;cuda" TIMEOUT 300)
endif()
