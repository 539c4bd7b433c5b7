# Stiff and extreme cases (issue #6; label extreme): the CI subset of bench/extreme/matrix.py, each N <= 32 and a few
# seconds. A run either completes with finite output and bounded bond strain (extreme_check.sh: h5py checks and the
# -integ_monitor_summary lines), or stops with the exact diagnosis, a non-zero exit and no output file
# (expect_error.sh checks that -o FILE is neither created nor changed and that no FILE.tmp.* is left).
set(OF_XCHECK ${CMAKE_CURRENT_SOURCE_DIR}/extreme_check.sh)
set(OF_XDIR ${CMAKE_CURRENT_BINARY_DIR}/extreme_runs)
file(MAKE_DIRECTORY ${OF_XDIR})

# extreme_complete(name TOL START ARGS...): orbitevolve ARGS completes, finite, max bond strain <= TOL at every step
function(extreme_complete name tol start)
  add_test(NAME extreme_${name} COMMAND ${OF_XCHECK} ${OF_RUN} ${OF_BIN}/orbitevolve ${OF_BIN} ${OF_SRC} ${tol} ${start} -- ${ARGN})
  set_tests_properties(extreme_${name} PROPERTIES LABELS "extreme" TIMEOUT 120 SKIP_RETURN_CODE 77 WORKING_DIRECTORY ${OF_XDIR})
endfunction()

# extreme_error(name MESSAGE ARGS...): orbitevolve ARGS exits non-zero with MESSAGE and leaves no output file
function(extreme_error name msg)
  add_test(NAME extreme_${name} COMMAND ${OF_ERR} "${msg}" ${OF_BIN}/orbitevolve ${ARGN} -o extreme_${name}.h5)
  set_tests_properties(extreme_${name} PROPERTIES LABELS "extreme" TIMEOUT 120 WORKING_DIRECTORY ${OF_XDIR})
endfunction()

# Stiff end (mu = 1e4, K = 1e3, N = 32: the RHS Jacobian's largest rate ~1e5): the default implicit method completes
# and the filament barely stretches (measured 7.5e-5); the paper's explicit Cash-Karp is held at its stability limit
# (mean step ~1.5e-5 against T = 8.4) and stops at the step budget with the advice to use the implicit scene.
extreme_complete(stiff_implicit 1e-3 straight -N 32 -mu 1e4 -K 1e3 -periods 1)
extreme_error(stiff_explicit_budget
  "An explicit method on this stiff case is held at its stability limit whatever the tolerance: use the default implicit scene (-integ_ts_type rodas5p), or raise -integ_ts_max_steps"
  -N 32 -mu 1e4 -K 1e3 -integ_ts_type rk -integ_ts_rk_type ck5 -integ_ts_max_steps 2000)

# Soft end: mu = 1e8, K = 1 in steady extension stretches the springs without bound (4e3 strain in one period
# without a limit): the default -integ_max_strain 10 stops it and says what to change.
extreme_error(soft_extension_strain_guard
  "exceeds -integ_max_strain 10. (min bead distance"
  -N 16 -mu 1e8 -K 1 -flow extension)
extreme_error(soft_extension_advice
  "The springs are too soft for this flow and the chain no longer models an inextensible filament: raise the stretching stiffness -K, lower -mu, or raise -integ_max_strain (0: no limit)"
  -N 16 -mu 1e8 -K 1 -flow extension)

# A filament carried far away: the stagnation-point flow (-x, y) moves the whole chain out like e^t, and over the long
# period T = 2 pi/0.1 it would reach ~1e13 L, where bond vectors lose ~14 digits (the paper's Cash-Karp then
# "completed" a ring start with beads at distance 0 in bench/results/extreme/matrix.csv): the run stops at 1e8 L and the
# diagnosis names that, not the springs.
extreme_error(carried_far_extension
  "L from the origin, carried there by the flow, and its bond vectors (differences of positions of that size) have lost"
  -N 8 -mu 1e4 -K 1e3 -sigma 0.1 -flow extension -integ_ts_max_steps 20000)

# An unstable integration (explicit 3bs at a fixed step 0.1, 10^3 x its stability limit): with the strain limit off the
# state grows until positions pass 1e8 L and is refused (before it overflows: no NaN reaches a file); with the
# default strain limit the jump is caught first.
extreme_error(blowup_nonfinite
  "blew up (positions beyond 1e8 L, bonds stretched as much: an instability, not a drift); nothing non-finite is written. The explicit method is unstable at this step size on this stiff problem: use the default implicit scene (-integ_ts_type rodas5p)"
  -N 16 -mu 1e4 -integ_ts_type rk -integ_ts_rk_type 3bs -integ_ts_adapt_type none -integ_dt0 0.1 -integ_max_strain 0)
extreme_error(blowup_strain_jump
  "The strain jumped far past the limit in one step: the integration is unstable"
  -N 16 -mu 1e4 -integ_ts_type rk -integ_ts_rk_type 3bs -integ_ts_adapt_type none -integ_dt0 0.1)

# Starts from nearly overlapping and very buckled shapes, fast forcing (sigma 10) and the stiff/soft ends of mu
# (measured max strains: ring 8e-3 / 0.10, overlapping ring 0.14, hairpin 2e-2 / 0.11, very buckled 0.11).
extreme_complete(ring_sigma10_mu1e4 0.05 ring:1.05 -N 16 -mu 1e4 -sigma 10 -periods 1)
extreme_complete(ring_sigma10_mu6.8e7 0.3 ring:1.05 -N 16 -mu 6.8e7 -sigma 10 -periods 1)
extreme_complete(ring_overlapping_mu1.7e5 0.3 ring:0.6 -N 16 -mu 1.7e5 -periods 1 -strobe 2)
extreme_complete(hairpin_sigma10_mu6.8e7 0.3 hairpin:1 -N 16 -mu 6.8e7 -sigma 10 -periods 1)
extreme_complete(very_buckled_sigma10_mu6.8e7 0.3 very_buckled -N 16 -mu 6.8e7 -sigma 10 -periods 1)
extreme_complete(ring_relax_stiff 0.01 ring:1.05 -N 8 -mu 1e4 -K 1e3 -flow none -periods 1)
extreme_complete(extension_stiff_sigma10 0.05 straight -N 8 -mu 1e4 -K 1e3 -sigma 10 -flow extension -periods 1)

# Implicit types with a Newton solve per step (BDF, ARKIMEX) at a loose tolerance in the buckling phase (N = 64,
# mu = 6.7e6, rtol 1e-3): a step whose Newton solve fails is retried smaller instead of aborting TSSolve with PETSc's
# "TSStep has failed due to DIVERGED_NONLINEAR_SOLVE" (measured strain 0.65 at this loose tolerance).
extreme_complete(bdf4_loose_newton_retry 1.0 straight -N 64 -mu 6.7e6 -integ_ts_type bdf -integ_ts_bdf_order 4 -integ_ts_rtol 1e-3 -integ_ts_atol 1e-5 -periods 1)
extreme_complete(arkimex4_loose_newton_retry 1.0 straight -N 64 -mu 6.7e6 -integ_ts_type arkimex -integ_ts_arkimex_type 4 -integ_ts_rtol 1e-3 -integ_ts_atol 1e-5 -periods 1)

# The monitors: -integ_monitor every k-th step, option range checks
add_test(NAME extreme_monitor_stride COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/orbit_run.sh -r "^  integ step +0 t " -r "^  integ step +50 t "
  -r "max bond strain [0-9.e+-]+  min distance/d [0-9.]+  E_bend" -x "^  integ step +(1|49|51) t " --
  ${OF_BIN}/orbitevolve -N 12 -mu 1e5 -periods 1 -integ_monitor -integ_monitor_stride 50 -quiet -o extreme_monitor.h5 -o_overwrite)
set_tests_properties(extreme_monitor_stride PROPERTIES LABELS "extreme" TIMEOUT 60 WORKING_DIRECTORY ${OF_XDIR})
extreme_error(monitor_stride0 "-integ_monitor_stride 0: must be >= 1" -N 8 -integ_monitor_stride 0)
extreme_error(max_strain_negative "-integ_max_strain -1.: must be a finite number >= 0 (0: no limit)" -N 8 -integ_max_strain -1)

# Newton on hard cases (orbitfind, N = 16, mu = 1e5, mode-2 guess): every failure ends with exit 3, a diagnosis that
# names the cause and what to change, and the best iterate (lowest residual seen) in <o>.best.h5 (extreme_newton.sh).
set(OF_XNEWTON ${CMAKE_CURRENT_SOURCE_DIR}/extreme_newton.sh)
set(OF_XORBIT ${OF_BIN}/orbitfind -orbit_space curvature -N 16 -mu 1e5 -orbit_guess mode:2 -orbit_guess_amplitude 2 -integ_ts_rtol 1e-8
  -integ_ts_atol 1e-10 -orbit_fd_h 1e-5 -stab 0 -quiet)
function(extreme_newton name msg)
  add_test(NAME extreme_newton_${name} COMMAND ${OF_XNEWTON} ${OF_RUN} "${msg}" -- ${OF_XORBIT} ${ARGN})
  set_tests_properties(extreme_newton_${name} PROPERTIES LABELS "extreme;orbit" TIMEOUT 120 SKIP_RETURN_CODE 77 WORKING_DIRECTORY ${OF_XDIR})
endfunction()
# GMRES stopped at its iteration limit
extreme_newton(gmres_limit "diagnosis: GMRES did not solve the Newton system (KSP DIVERGED_ITS after 1 iterations: the iteration limit -ksp_max_it was reached)"
  -ksp_max_it 1)
# Newton steps 30x too long: the residual grows 4.5 -> 1.3e5 (divergence); the best iterate is the guess
extreme_newton(divergence "diagnosis: divergence: the residual grew beyond -snes_divergence_tolerance times the first"
  -snes_linesearch_type basic -snes_linesearch_damping 30)
# the same, with a step budget (200) that the guess's map fits (165 steps with rodas5p, rtol 1e-8, corotating frame)
# and the first long step's (263) does not
extreme_newton(trial_map_fails "diagnosis: the map could not be evaluated at a Newton trial point (1 failure(s); the last: time integration stopped at t = "
  -snes_linesearch_type basic -snes_linesearch_damping 30 -orbit_adapt_tol 0 -integ_ts_max_steps 200)
# an unreachable tolerance (1e-13 with a map at integrator rtol 1e-5): the residual stalls at the map's noise and
# Newton stops early (before -snes_max_it 30); with -orbit_stagnation 0 it runs to the limit and says it stalled
extreme_newton(stagnation "diagnosis: stagnation: stopped early, the last -orbit_stagnation 5 Newton iterations reduced |F^p(x) - x| less than 2x"
  -integ_ts_rtol 1e-5 -integ_ts_atol 1e-7 -orbit_fd_h 1e-4 -orbit_rtol 1e-13 -orbit_atol 1e-15 -orbit_adapt_tol 0
  -orbit_error_budget 0 -snes_max_it 30 -snes_linesearch_type basic)
extreme_newton(stagnation_max_it "stagnation, the residual fell less than 10x over the last 2 iterations"
  -integ_ts_rtol 1e-5 -integ_ts_atol 1e-7 -orbit_fd_h 1e-4 -orbit_rtol 1e-13 -orbit_atol 1e-15 -orbit_adapt_tol 0
  -orbit_error_budget 0 -snes_max_it 12 -snes_linesearch_type basic -orbit_stagnation 0)
# the iteration limit while Newton still converges
extreme_newton(max_it "diagnosis: no convergence in -snes_max_it 1 Newton iterations (last residual"
  -snes_max_it 1)
