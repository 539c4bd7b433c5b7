# The tangent of the map (src/tangent.c) against central frozen differences
orbitfind_unit_test(test_tangent LABELS orbit TIMEOUT 900)
