# The tangent of the map (src/tangent.c) against central frozen differences
orbitfind_unit_test(test_tangent LABELS orbit TIMEOUT 900)
# The analytic Jacobian products against the dense Jacobians and central differences
orbitfind_unit_test(test_jvp LABELS orbit)
