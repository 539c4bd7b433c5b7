# Phase classification and parameter sweeps (label phase): the classifier on synthetic sequences (test_phase.c),
# and orbitsweep driver runs at N = 16: 2 ranks == 1 rank bitwise, resume skips and continues, error paths.
orbitfind_unit_test(test_phase LABELS phase TIMEOUT 60)

set(OF_SWEEP ${OF_BIN}/orbitsweep)
set(OF_SWCHECK ${CMAKE_CURRENT_SOURCE_DIR}/sweep_check.sh)
set(OF_SWDIR ${CMAKE_CURRENT_BINARY_DIR}/sweep_runs)
file(MAKE_DIRECTORY ${OF_SWDIR})

# phase_test(name COMMAND ...): a driver test in sweep_runs
function(phase_test name)
  cmake_parse_arguments(P "" "" "COMMAND" ${ARGN})
  add_test(NAME ${name} COMMAND ${P_COMMAND})
  set_tests_properties(${name} PROPERTIES LABELS "phase" TIMEOUT 120 SKIP_RETURN_CODE 77 WORKING_DIRECTORY ${OF_SWDIR})
endfunction()

# 2 ranks == 1 rank bitwise (N = 24, 4 points, 6 periods); resume skips, continues bitwise, refuses another model
phase_test(sweep_mpi COMMAND ${OF_SWCHECK} mpi ${OF_RUN} ${OF_SWEEP})
phase_test(sweep_resume COMMAND ${OF_SWCHECK} resume ${OF_RUN} ${OF_SWEEP})
# killed mid-run (checkpoint every period), rerun: continues from the checkpoint, equals an uninterrupted run bitwise
phase_test(sweep_interrupt COMMAND ${OF_SWCHECK} interrupt ${OF_RUN} ${OF_SWEEP})
# -sweep_batch: ensembles of points of one sigma (2 ranks == 1 rank, close to unbatched, resume, a failing member)
phase_test(sweep_batch COMMAND ${OF_SWCHECK} batch ${OF_RUN} ${OF_SWEEP})
# a sweep point is the orbitevolve run with the same options, bitwise
phase_test(sweep_evolve COMMAND env EVOLVE=${OF_BIN}/orbitevolve ${OF_SWCHECK} evolve ${OF_RUN} ${OF_SWEEP})
# a failed integration is recorded per point (exit 3), skipped on rerun, run again with -sweep_retry_failed
phase_test(sweep_failed COMMAND ${OF_SWCHECK} failed ${OF_RUN} ${OF_SWEEP})

# Error paths: exact message, non-zero exit ("tag|message|args..."; expect_error.sh)
set(OF_SWERR
  "sigma_given|-sigma: orbitsweep sets mu and sigma per point|-sigma|1|-sweep_points|1e5,1|-sweep_dir|e.d"
  "no_dir|-sweep_dir: a directory for the point files is required (e.g. -sweep_dir sweep.d)|-sweep_points|1e5,1"
  "no_points|orbitsweep needs points: -sweep_mu (or -sweep_mu_range) and -sweep_sigma (or -sweep_sigma_range), or -sweep_points|-sweep_mu|1e5|-sweep_dir|e.d"
  "points_odd|-sweep_points: expected pairs mu,sigma (got 3 values)|-sweep_points|1e5,1,2e5|-sweep_dir|e.d"
  "points_negative|-sweep_points: point 1 (mu 200000., sigma -1.): mu and sigma must be finite numbers > 0|-sweep_points|1e5,1,2e5,-1|-sweep_dir|e.d"
  "points_and_grid|-sweep_points: give either a point list or a grid (-sweep_mu*/-sweep_sigma*), not both|-sweep_points|1e5,1|-sweep_mu|1e5|-sweep_dir|e.d"
  "mu_and_range|-sweep_mu and -sweep_mu_range: give one of them|-sweep_mu|1e5|-sweep_mu_range|1e5,1e6,3|-sweep_sigma|1|-sweep_dir|e.d"
  "range_count|-sweep_mu_range 100000.,1e+06,2.5: the count n must be an integer in [2, 4096]|-sweep_mu_range|1e5,1e6,2.5|-sweep_sigma|1|-sweep_dir|e.d"
  "range_order|-sweep_sigma_range 2.,1.,3.: need 0 < lo < hi|-sweep_sigma_range|2,1,3|-sweep_mu|1e5|-sweep_dir|e.d"
  "range_len|-sweep_sigma_range: expected three values lo,hi,n (got 2)|-sweep_sigma_range|1,2|-sweep_mu|1e5|-sweep_dir|e.d"
  "mu_value|-sweep_mu: value 0. must be a finite number > 0|-sweep_mu|1e5,0|-sweep_sigma|1|-sweep_dir|e.d"
  "periods|-sweep_periods 2: must be >= 3|-sweep_periods|2|-sweep_points|1e5,1|-sweep_dir|e.d"
  "strobe|-sweep_strobe 0: must be >= 1|-sweep_strobe|0|-sweep_points|1e5,1|-sweep_dir|e.d"
  "batch|-sweep_batch 0: must be in [1, 1024]|-sweep_batch|0|-sweep_points|1e5,1|-sweep_dir|e.d"
  "batch_frame|-integ_frame corotating: an ensemble (-sweep_batch, -orbit_fd_batch) integrates in lab axes only, use -integ_frame lab or no batch|-sweep_batch|2|-integ_frame|corotating|-N|8|-sweep_points|1e5,1,2e5,1|-sweep_dir|e.d"
  "checkpoint|-sweep_checkpoint_interval 0.: must be > 0|-sweep_checkpoint_interval|0|-sweep_points|1e5,1|-sweep_dir|e.d"
  "repeat_tol|-phase_repeat_tol 2.: must be in (0, 1)|-phase_repeat_tol|2|-sweep_points|1e5,1|-sweep_dir|e.d"
  "straight_tol|-phase_straight_tol 0.: must be a finite number > 0|-phase_straight_tol|0|-sweep_points|1e5,1|-sweep_dir|e.d"
  "max_period|-phase_max_period 9: must be in [1, 8]|-phase_max_period|9|-sweep_points|1e5,1|-sweep_dir|e.d"
  "transient|-phase_transient 0: must be >= 1|-phase_transient|0|-sweep_points|1e5,1|-sweep_dir|e.d"
  "duplicate|points 0 and 2 (mu 100000, sigma 1) are the same point (to 10 digits): give each point once|-sweep_points|1e5,1,2e5,1,1e5,1|-sweep_dir|e.d"
  "duplicate_grid|points 0 and 1 (mu 100000, sigma 1) are the same point (to 10 digits): give each point once|-sweep_mu|1e5,1e5|-sweep_sigma|1|-sweep_dir|e.d"
  "model_N|-N 2: the number of beads must be in [3, 100000]|-N|2|-sweep_points|1e5,1|-sweep_dir|e.d")
foreach(e ${OF_SWERR})
  string(REPLACE "|" ";" parts "${e}")
  list(GET parts 0 tag)
  list(GET parts 1 msg)
  list(SUBLIST parts 2 -1 args)
  phase_test(sweep_error_${tag} COMMAND ${OF_ERR} "${msg}" ${OF_SWEEP} ${args})
endforeach()
# messages with ';' cannot travel through a CMake list: add_test() with quoted arguments
add_test(NAME sweep_error_mu_given COMMAND ${OF_ERR} "-mu: orbitsweep sets mu and sigma per point; give them with -sweep_mu/-sweep_mu_range and -sweep_sigma/-sweep_sigma_range, or -sweep_points mu1,sigma1,..."
  ${OF_SWEEP} -mu 1e5 -sweep_points 1e5,1 -sweep_dir e.d)
add_test(NAME sweep_error_between_tol COMMAND ${OF_ERR} "-phase_between_tol 0.001: must be finite and >= -phase_repeat_tol (0.02)"
  ${OF_SWEEP} -phase_between_tol 1e-3 -sweep_points 1e5,1 -sweep_dir e.d)
set_tests_properties(sweep_error_mu_given sweep_error_between_tol PROPERTIES LABELS "phase" TIMEOUT 60 WORKING_DIRECTORY ${OF_SWDIR})
