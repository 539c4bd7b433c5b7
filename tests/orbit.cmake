# Orbit solver tests (label orbit; the stability tests also stability): library API unit tests and orbitfind
# driver runs (README quick start, -stab 0, the -o file schema, error paths with their exact messages).
orbitfind_unit_test(test_orbit LABELS orbit TIMEOUT 600)
orbitfind_unit_test(test_stability LABELS orbit;stability TIMEOUT 600)

set(OF_ORBITFIND ${OF_BIN}/orbitfind)
set(OF_ORUN ${CMAKE_CURRENT_SOURCE_DIR}/orbit_run.sh)
set(OF_QS_FILE orbit_quickstart.h5)

# README quick start (options/quickstart.opts: N = 64, sigma 0.5, mu 6.44e5, a buckled period-2 orbit in shape
# unknowns, with multipliers); its file is the fixture of the schema check and of the error paths that need an
# existing orbit file. A periodic orbit of the filament: it does not turn, and no reset-map warning is printed.
add_test(NAME orbit_quickstart COMMAND ${OF_ORUN} -r "^  CONVERGED: " -x "NOT CONVERGED" -x "RESET-MAP" -r "Floquet multipliers"
  -r "^Orbit [(]period 2, shape space" -r "^  guess: free evolution over 20 periods ends two_period" -x "Warning: -orbit_guess"
  -r "net rotation over 2 periods -?[0-9.]+e-(0[7-9]|1[0-9]) rad" -x "WARNING: the orbit returns turned"
  -r "Wrote orbit to ${OF_QS_FILE}" -- ${OF_ORBITFIND} -options_file ${OF_SRC}/options/quickstart.opts -o ${OF_QS_FILE} -o_overwrite)
# the quick start's orbit re-integrated from its written positions returns, orientation included (1e-6 L, rad)
add_test(NAME orbit_quickstart_returns COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/orbit_returns.sh ${OF_BIN}/orbitevolve
  ${OF_QS_FILE} 2 1e-6 pass -N 64 -sigma 0.5 -mu 6.44e5)
set_tests_properties(orbit_quickstart_returns PROPERTIES FIXTURES_REQUIRED orbit_qs_file LABELS orbit TIMEOUT 300
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
# the paper's curvature unknowns at N = 32, mu 0.84e6, p = 1: a fixed point of the reset map that
# turns 5e-3 rad a period; the report says so in its first line, and re-integrated it does not return (1e-3)
add_test(NAME orbit_curvature_reset COMMAND ${OF_ORUN} -r "^Fixed point of the curvature [(]reset[)] map, NOT a periodic orbit"
  -r "^  CONVERGED TO A RESET-MAP FIXED POINT: " -r "^  WARNING: the orbit returns turned by more than 1e-06 rad"
  -- ${OF_ORBITFIND} -N 32 -mu 0.84e6 -sigma 0.75 -p 1 -orbit_guess evolve:10 -orbit_space curvature
  -o curvature_reset.h5 -o_overwrite)
set_tests_properties(orbit_curvature_reset PROPERTIES FIXTURES_SETUP orbit_cr_file)
add_test(NAME orbit_curvature_reset_misses COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/orbit_returns.sh ${OF_BIN}/orbitevolve
  curvature_reset.h5 1 1e-3 fail -N 32 -sigma 0.75 -mu 0.84e6)
set_tests_properties(orbit_curvature_reset orbit_curvature_reset_misses PROPERTIES LABELS orbit TIMEOUT 300
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(orbit_curvature_reset_misses PROPERTIES FIXTURES_REQUIRED orbit_cr_file)
set_tests_properties(orbit_quickstart PROPERTIES FIXTURES_SETUP orbit_qs_file)

# -o file schema (docs/output.md), checked with /usr/bin/python3 + h5py (skipped when missing)
add_test(NAME orbit_h5_schema COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/orbit_h5check.sh ${OF_QS_FILE} 64 2)
set_tests_properties(orbit_h5_schema PROPERTIES FIXTURES_REQUIRED orbit_qs_file SKIP_RETURN_CODE 77)

# -stab 0 computes nothing after the orbit; -stab 1 does (right-hand-side counts from -log_view)
add_test(NAME orbit_stab0 COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/orbit_stab0.sh ${OF_ORBITFIND} -orbit_space curvature -N 16 -mu 1e5
  -orbit_guess mode:2 -orbit_guess_amplitude 2 -integ_ts_rtol 1e-8 -integ_ts_atol 1e-10 -orbit_fd_h 1e-5 -quiet)

# error paths: non-zero exit and the exact message
add_test(NAME orbit_err_p0 COMMAND ${OF_ERR} "-p 0: the period must be an integer >= 1" ${OF_ORBITFIND} -p 0)
add_test(NAME orbit_err_guess_missing COMMAND ${OF_ERR} "cannot read file missing.h5 (missing or unreadable)"
  ${OF_ORBITFIND} -N 16 -orbit_guess file:missing.h5)
add_test(NAME orbit_err_guess_other_N COMMAND ${OF_ERR}
  "${OF_QS_FILE} has N = 64, dim = 2 but this run has -N 16 -dim 2: pass the file's -N/-dim"
  ${OF_ORBITFIND} -N 16 -orbit_guess file:${OF_QS_FILE})
add_test(NAME orbit_err_guess_bogus COMMAND ${OF_ERR} "-orbit_guess bogus: must be evolve:<n>, file:<path.h5>[:row], mode:<k> or straight"
  ${OF_ORBITFIND} -N 16 -orbit_guess bogus)
add_test(NAME orbit_err_fd_batch_frame COMMAND ${OF_ERR} "-orbit_fd_batch: the ensemble of the two replays integrates in lab axes, this map in the corotating frame (-integ_frame, which is corotating by default for planar CPU runs): add -integ_frame lab or use -orbit_fd_batch 0"
  ${OF_ORBITFIND} -N 8 -orbit_fd_batch 1 -o e.h5)
add_test(NAME orbit_err_space_bogus COMMAND ${OF_ERR} "Unknown option bogus for -orbit_space. Available options: curvature shape"
  ${OF_ORBITFIND} -N 16 -orbit_space bogus)
add_test(NAME orbit_err_o_exists COMMAND ${OF_ERR} "-o ${OF_QS_FILE}: the file exists; pass -o_overwrite to replace it"
  ${OF_ORBITFIND} -N 16 -mu 1e5 -o ${OF_QS_FILE})
# an option that takes a value but is given without one (PETSc would leave it unset and run at the default: "-mu -p 2"
# would run at mu = 8.4e5), in a prefixed block and as the last argument
add_test(NAME orbit_err_no_value COMMAND ${OF_ERR} "-mu: needs a value (it is followed by another option or by nothing)"
  ${OF_ORBITFIND} -N 16 -mu -p 2 -o e_novalue.h5)
add_test(NAME orbit_err_no_value_prefixed COMMAND ${OF_ERR} "-orbit_rtol: needs a value (it is followed by another option or by nothing)"
  ${OF_ORBITFIND} -N 16 -o e_novalue.h5 -orbit_rtol)
add_test(NAME orbit_err_fd_h_min COMMAND ${OF_ERR} "-orbit_fd_h_min 0.0001: must be in (0, -orbit_fd_h = 1e-05]"
  ${OF_ORBITFIND} -N 16 -orbit_fd_h_min 1e-4 -o e_fdhmin.h5)
# Newton's products at a strongly unstable orbit (N = 64, sigma 0.75, the period-2 orbit past its fold, |m| up to 8.3;
# tests/data/p2-n64-4.18e5.h5, its point at 4.179195e5): at 4.19e5 forward differences at the default step 1e-5 stall
# at a residual of 3.6e-4 (fd_refine_off: exit 3, a stagnation diagnosis); refined (StrobeRefineDerivativeStep) to
# central differences at 1e-6 Newton converges to the map's accuracy (fd_refine). The tangent's products
# (-orbit_jacobian tangent) need no refinement there: Newton converges to the map's accuracy at once
set(OF_UNSTABLE ${OF_ORBITFIND} -N 64 -sigma 0.75 -p 2 -orbit_space shape -mu 4.19e5 -orbit_guess file:${OF_SRC}/tests/data/p2-n64-4.18e5.h5
  -stab 0 -orbit_adapt_tol 0 -orbit_stagnation 3)
set(OF_FDREF ${OF_UNSTABLE} -orbit_jacobian fd)
add_test(NAME orbit_tangent_unstable COMMAND ${OF_ORUN} -r "^  CONVERGED: " -x "NOT CONVERGED" -x "refined"
  -r "residual re-evaluated outside the solver: [0-9.e+-]+ absolute, [0-9.]+e-(09|1[0-9]) relative" -- ${OF_UNSTABLE}
  -orbit_jacobian tangent)
add_test(NAME orbit_fd_refine COMMAND ${OF_ORUN} -r "^  CONVERGED: " -x "NOT CONVERGED"
  -r "^  Newton failed on the products D F\\^p v 1 time[(]s[)] [(]GMRES failed or Newton stalled[)]: their step was refined to 1e-06 relative"
  -r "residual re-evaluated outside the solver: [0-9.e+-]+ absolute, [0-9.]+e-(09|1[0-9]) relative" -- ${OF_FDREF})
add_test(NAME orbit_fd_refine_off COMMAND ${OF_ORUN} -e 3 -r "^  NOT CONVERGED: DIVERGED_LOCAL_MIN" -r "diagnosis: stagnation" -x "refined"
  -- ${OF_FDREF} -orbit_fd_h_min 1e-5)
# a converged orbit read back as the guess is converged already: its residual with the final map skips the stages of
# looser maps, which would move it (3 Newton iterations and 42 maps without the check)
add_test(NAME orbit_guess_file_converged COMMAND ${OF_ORUN} -r "^  CONVERGED: [A-Z_]+ after 0 Newton and 0 GMRES iterations, [1-6] map evaluations"
  -- ${OF_ORBITFIND} -options_file ${OF_SRC}/options/quickstart.opts -orbit_guess file:${OF_QS_FILE} -stab 0)
set_tests_properties(orbit_err_guess_other_N orbit_err_o_exists orbit_guess_file_converged PROPERTIES FIXTURES_REQUIRED orbit_qs_file)
# a violently unstable straight orbit (N = 32, sigma 0.25, mu 1e6: x = 0 maps to amplified integration noise, |F(0)| ~ 40)
# stops Newton (exit 3) and the diagnosis says that x = 0 is the orbit exactly and how to take its multipliers; the
# header names the guess (not "given")
add_test(NAME orbit_straight_unstable_hint COMMAND ${OF_ERR} "The straight orbit (x = 0 in curvature space) is an orbit exactly"
  ${OF_ORBITFIND} -N 32 -sigma 0.25 -mu 1e6 -orbit_guess straight -orbit_space curvature -quiet -o straight_unstable.h5)

# -p 1 from a two-period attractor (N = 64, sigma 0.5, mu 6.44e5: the Fig. 3 grid's two-period point, mirror 2-cycle):
# the guess's free evolution is classified, a warning names the period that would start close, and the diagnosis of
# the failed solve repeats it
add_test(NAME orbit_guess_period_hint COMMAND ${OF_ERR} "The guess's free evolution had settled on period 2, which does not divide -p 1: try -p 2"
  ${OF_ORBITFIND} -N 64 -sigma 0.5 -mu 643701 -p 1 -orbit_guess evolve:20 -snes_max_it 2 -stab 0 -quiet)

# the straight orbit in shape unknowns (N = 32, sigma 0.75, mu 1.5e5, dense): rotated straight rods are orbits too, so
# its multiplier 1 (1 + 1e-8 from rounding) is the rigid rotation's, found by its eigenvector and not counted; the
# leading one besides it is curvature space's 0.7631 to the bond-strain error (1e-3 at N = 32: 0.7640). Newton takes
# frozen differences here: on this family of orbits D F^p - I is singular, and Newton on the tangent (exact or stored)
# stalls at 1e-6 where differences reach 2e-8 (docs/limits.md)
add_test(NAME orbit_shape_straight_neutral COMMAND ${OF_ORUN} -r "^  multiplier 0 [(][+](1[.]0000000|0[.]9999999)[0-9]+[)] is the rigid rotation [(][|]cos[|] with the rotation generator 0[.]99"
  -r "^  0 multiplier[(]s[)] outside the unit circle besides the rotation's: STABLE [(]leading [|]m[|] = 7[.]6[34][0-9]+e-01[)]" -x "WARNING"
  -- ${OF_ORBITFIND} -N 32 -sigma 0.75 -mu 1.5e5 -orbit_guess straight -orbit_space shape -stab_dense -o shape_straight.h5 -o_overwrite
  -orbit_jacobian fd)
set_tests_properties(orbit_quickstart orbit_h5_schema orbit_stab0 orbit_shape_straight_neutral orbit_guess_period_hint orbit_err_p0 orbit_err_guess_missing orbit_err_guess_other_N
  orbit_err_guess_bogus orbit_err_fd_batch_frame orbit_err_space_bogus orbit_err_no_value orbit_err_no_value_prefixed orbit_err_o_exists orbit_straight_unstable_hint orbit_err_fd_h_min orbit_fd_refine orbit_fd_refine_off orbit_tangent_unstable orbit_guess_file_converged PROPERTIES LABELS orbit TIMEOUT 300
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

# options/headline.opts (N = 256, p = 2) at N = 48, as typed otherwise: the default guess (evolve:20) and the default
# shape unknowns converge to the period-2 orbit of the filament (it does not turn)
add_test(NAME orbit_scene_headline COMMAND ${OF_ORUN} -r "^Orbit [(]period 2, shape space" -r "N = 48, dim = 2, mu = 840000., sigma = 0.75"
  -r "^  CONVERGED: " -r "net rotation over 2 periods -?[0-9.]+e-(0[7-9]|1[0-9]) rad"
  -- ${OF_ORBITFIND} -options_file ${OF_SRC}/options/headline.opts -N 48 -stab 0)
set_tests_properties(orbit_scene_headline PROPERTIES LABELS orbit TIMEOUT 300 WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

# Floquet multipliers of the straight orbit by two independent paths: free evolution (snapshot Ritz values,
# tools/straight_dmd.py) against the dense shape-space monodromy
add_test(NAME orbit_floquet_free COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/floquet_free.sh ${OF_BIN}/orbitevolve
  ${OF_ORBITFIND} ${OF_SRC}/tools/straight_dmd.py)
# the same for the rod at 70 degrees, whose multipliers differ from the rod along y's; with its 180-degree turn
add_test(NAME orbit_floquet_free_angle COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/floquet_free.sh ${OF_BIN}/orbitevolve
  ${OF_ORBITFIND} ${OF_SRC}/tools/straight_dmd.py 70)
set_tests_properties(orbit_floquet_free orbit_floquet_free_angle PROPERTIES LABELS "orbit;stability" TIMEOUT 300 SKIP_RETURN_CODE 77)

# -orbit_deflate with an orbit file deflates its whole cycle: from the quick start's second state, with only its first
# state deflated, Newton returns the same orbit one period on (0 iterations); with the file's cycle deflated that guess
# is deflated state 1 itself, a one-line user error (PETSC_ERR_ARG_WRONG, 62) before any Newton step
add_test(NAME orbit_deflate_one_state COMMAND ${OF_ORUN} -r "guess file:.*:1, 1 state[(]s[)] deflated[)]"
  -r "^  CONVERGED: .* after 0 Newton" -- ${OF_ORBITFIND} -options_file ${OF_SRC}/options/quickstart.opts -stab 0
  -orbit_guess file:${OF_QS_FILE}:1 -orbit_deflate ${OF_QS_FILE}:0 -o deflate_one.h5 -o_overwrite)
add_test(NAME orbit_deflate_cycle COMMAND ${OF_ORUN} -e 62
  -r "^orbitfind: error: -orbit_guess file:.*:1: the guess is deflated state 1 [(]-orbit_deflate[)]" -x "CONVERGED"
  -- ${OF_ORBITFIND} -options_file ${OF_SRC}/options/quickstart.opts -stab 0 -orbit_guess file:${OF_QS_FILE}:1
  -orbit_deflate ${OF_QS_FILE} -o deflate_cycle.h5 -o_overwrite)
set_tests_properties(orbit_deflate_one_state orbit_deflate_cycle PROPERTIES FIXTURES_REQUIRED orbit_qs_file
  LABELS orbit TIMEOUT 300 WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
