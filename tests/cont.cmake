# Continuation (orbitcont, label cont): the fold of the buckled period-1 branch at N = 32 (mu ~ 1.953e5) located
# and turned, a restart that continues identically, branch switching at a period doubling, several starts over
# 2 MPI ranks equal to 1 rank, and error paths with their exact messages. Driver runs work in build/tests/cont_runs.
# the special-point logic (which crossings a step reports) on synthetic multipliers
orbitfind_unit_test(test_crossings LABELS cont TIMEOUT 60)
# These scenes were built on the paper's curvature map (fold, branch point, period doubling of the reset map at
# N = 32): they pin -orbit_space curvature, and the runs that test shape unknowns say -orbit_space shape after it.
set(OF_CONT ${OF_BIN}/orbitcont -orbit_space curvature)
set(OF_CCHECK ${CMAKE_CURRENT_SOURCE_DIR}/cont_check.sh)
set(OF_CDIR ${CMAKE_CURRENT_BINARY_DIR}/cont_runs)
file(MAKE_DIRECTORY ${OF_CDIR})
# integrator rtol 1e-9 (map error ~1e-6 at N = 32 with rodas5p, whose error is ~18x rodasp's at equal rtol on this
# coarse chain) with corrector and orbit rtol 1e-6: cheaper than the defaults. With rodasp at rtol 1e-8 the fold moved
# by 4e-5 relative (1.95291e5 vs 1.95283e5 at the defaults, bench/RESULTS.md).
set(OF_CONT_TOL -integ_ts_rtol 1e-9 -integ_ts_atol 1e-11 -cont_rtol 1e-6)
set(OF_FOLD_ARGS -N 32 -mu 2e5 -orbit_guess evolve:30 -orbit_rtol 1e-6 -cont_direction -1 -cont_ds 0.25 -cont_ds_max 0.25
  -cont_max_steps 6 -cont_stab 0 -quiet ${OF_CONT_TOL})

# the buckled branch from mu = 2e5 downwards: a fold, located, and the branch turns back (cont_check.sh fold)
add_test(NAME cont_fold_run COMMAND ${OF_RUN} ${OF_CONT} ${OF_FOLD_ARGS} -o fold.h5 -o_overwrite)
set_tests_properties(cont_fold_run PROPERTIES FIXTURES_SETUP cont_fold)
add_test(NAME cont_fold COMMAND ${OF_CCHECK} fold fold.h5)
# the locator says what it does under -cont_monitor, one line per trial (at N = 256 a trial takes 10-30 minutes, and a
# silent hour of locating is easily taken for a stuck corrector)
add_test(NAME cont_locate_monitor COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/orbit_run.sh
  -r "^  cont: locating the fold between mu = 1[.]95[0-9]+e[+]05 and 1[.]95[0-9]+e[+]05 [(]test function "
  -r "^  cont:   trial 0 at mu = 1[.]9528[0-9]+e[+]05: test function [-0-9.e+]+ [(]Newton [0-9]+[)]"
  -r "^  cont   [0-9]+  branch 0 [(]p 1[)]  mu 1[.]95282[0-9]e[+]05 .* fold$" --
  ${OF_CONT} ${OF_FOLD_ARGS} -cont_monitor -o locate_monitor.h5 -o_overwrite)
# restart from point 2 of that run: the next points are the same (cont_check.sh restart)
add_test(NAME cont_restart_run COMMAND ${OF_RUN} ${OF_CONT} -N 32 -cont_restart fold.h5:2 -cont_direction -1 -cont_ds_max 0.25
  -cont_max_steps 2 -cont_stab 0 -quiet ${OF_CONT_TOL} -o restart.h5 -o_overwrite)
set_tests_properties(cont_restart_run PROPERTIES FIXTURES_REQUIRED cont_fold FIXTURES_SETUP cont_restart)
add_test(NAME cont_restart COMMAND ${OF_CCHECK} restart fold.h5 restart.h5 2)
set_tests_properties(cont_fold cont_restart_run PROPERTIES FIXTURES_REQUIRED cont_fold)
set_tests_properties(cont_restart PROPERTIES FIXTURES_REQUIRED "cont_fold;cont_restart")
# and back from there (-cont_reverse): towards point 1
add_test(NAME cont_reverse_run COMMAND ${OF_RUN} ${OF_CONT} -N 32 -cont_restart fold.h5:2 -cont_reverse -cont_ds_max 0.25
  -cont_max_steps 1 -cont_stab 0 -quiet ${OF_CONT_TOL} -o reverse.h5 -o_overwrite)
set_tests_properties(cont_reverse_run PROPERTIES FIXTURES_REQUIRED cont_fold FIXTURES_SETUP cont_reverse)
add_test(NAME cont_reverse COMMAND ${OF_CCHECK} reverse fold.h5 reverse.h5 2)
set_tests_properties(cont_reverse PROPERTIES FIXTURES_REQUIRED "cont_fold;cont_reverse")

# from the first point after the fold, with multipliers (dense): the branch crosses the straight orbit, where a real
# multiplier crosses +1: a branch point, located (cont_check.sh bp); -cont_switch then follows the other branch through
# it, the straight one, for 2 steps (cont_check.sh bpswitch: this branch leaves the point along the +1 eigenvector, so
# the switch direction is the second null vector of the bordered Jacobian, (z, 1) with z W-orthogonal to that
# eigenvector, SecondNullVector). At the default -cont_locate_tol 1e-4: with the direction from the singular solve
# instead, the first step fails or not depending on the precision of the location and on the rounding of the
# right-hand side (bench/RESULTS.md).
add_test(NAME cont_bp_run COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/orbit_run.sh -r "note: a straight branch, the rod at 90 degrees from x"
  -r "symmetry: the critical vector keeps the orbit's point symmetry" -x "symmetry: the critical vector breaks" -- ${OF_CONT} -N 32 -cont_restart fold.h5:5 -cont_direction -1 -cont_ds_max 0.25
  -cont_max_steps 2 -cont_switch -cont_max_branches 2 -stab_dense -quiet ${OF_CONT_TOL} -o bp.h5 -o_overwrite)
set_tests_properties(cont_bp_run PROPERTIES FIXTURES_REQUIRED cont_fold FIXTURES_SETUP cont_bp)
add_test(NAME cont_bp COMMAND ${OF_CCHECK} bp bp.h5)
add_test(NAME cont_bp_switch COMMAND ${OF_CCHECK} bpswitch bp.h5)
# the turn of every point: zero on the straight branch, growing with the amplitude on the buckled one (fold.h5 has both
# sides of the fold, bp.h5 the straight branch)
add_test(NAME cont_turn COMMAND ${OF_CCHECK} turn fold.h5)
add_test(NAME cont_turn_straight COMMAND ${OF_CCHECK} turn bp.h5)
set_tests_properties(cont_bp cont_bp_switch cont_turn_straight PROPERTIES FIXTURES_REQUIRED cont_bp)
set_tests_properties(cont_turn PROPERTIES FIXTURES_REQUIRED cont_fold)

# a tangent solve that fails after a converged corrector takes the secant from the last point as the tangent: with
# the KSP cut to 6 iterations (and SNES allowed its failed linear solves) every tangent solve fails, the branch still
# goes through the fold of fold.h5 on converged points, and the fold is reported as not located (its locator needs
# true tangents)
add_test(NAME cont_tangent_secant_run COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/orbit_run.sh
  -r "the tangent solve at mu = [0-9.e+]+ failed; the secant from the last point is its tangent"
  -r "a fold between mu = 195319[.] and 195403[.] could not be located" --
  ${OF_CONT} -N 32 -cont_restart fold.h5:1 -cont_ds_max 0.25 -cont_max_steps 5 -cont_stab 0 -cont_monitor ${OF_CONT_TOL}
  -cont_ksp_max_it 6 -cont_snes_max_linear_solve_fail 1000 -o secant.h5 -o_overwrite)
set_tests_properties(cont_tangent_secant_run PROPERTIES FIXTURES_REQUIRED cont_fold FIXTURES_SETUP cont_secant)
add_test(NAME cont_tangent_secant COMMAND ${OF_CCHECK} turns secant.h5)
set_tests_properties(cont_tangent_secant PROPERTIES FIXTURES_REQUIRED cont_secant)

# Newton's products at a strongly unstable orbit (orbit_fd_refine): at the default step the first tangent solve of
# the N = 64 period-2 branch past its fold fails (GMRES breaks down); the step is refined to 1e-6 for the branch and
# the branch goes on (without the refinement it is LOST there)
# with -orbit_jacobian fd (the default; the map's tangent needs no refinement there: cont_tangent_unstable)
set(OF_CONT_UNSTABLE ${OF_CONT} -N 64 -sigma 0.75 -p 2 -orbit_space shape -mu 4.179195e5
  -orbit_guess file:${OF_SRC}/tests/data/p2-n64-4.18e5.h5 -orbit_adapt_tol 0 -cont_direction 1 -cont_ds 0.01
  -cont_max_steps 1 -cont_stab 0 -cont_monitor)
add_test(NAME cont_fd_refine COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/orbit_run.sh
  -r "cont: GMRES failed in the tangent solve at mu = 4[.]179195e[+]05; the products D F\\^p v are now central differences at relative step 1e-06 on this branch"
  -r "^  cont   1  branch 0 [(]p 2[)]  mu 4[.]2[0-9]+e[+]05 .* Newton [1-8] " -x "LOST" -x "secant" --
  ${OF_CONT_UNSTABLE} -orbit_jacobian fd -o fd_refine.h5 -o_overwrite)
add_test(NAME cont_tangent_unstable COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/orbit_run.sh
  -r "^  cont   1  branch 0 [(]p 2[)]  mu 4[.]2[0-9]+e[+]05 .* Newton [1-8] " -x "LOST" -x "secant" -x "GMRES failed" --
  ${OF_CONT_UNSTABLE} -orbit_jacobian tangent -o tangent_unstable.h5 -o_overwrite)

# the jump check (-cont_max_correction): from point 5 of fold.h5 one step of 0.8 lands on the branch with a corrector
# that moved the point 0.064 steps from the prediction; with the bound set to 0.05 that step is refused as a jump and
# halved, and the accepted one moved it less (0.033); cont_check.sh correction recomputes both from the files. (At
# N = 256 the default 0.5 refuses the jump from the buckled orbit onto a straight rod that 1 let through, 0.73 steps.)
foreach(k 1 0.05)
  set(jump_re)
  if(k STREQUAL "0.05")
    set(jump_re -r "moved the point 0[.]0[6-9] steps from the prediction .* a jump" -r "step 8[.]000e-01 from mu = [0-9.e+]+ refused")
  endif()
  add_test(NAME cont_jump_${k}_run COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/orbit_run.sh ${jump_re} -- ${OF_CONT} -N 32 -cont_restart fold.h5:5
    -cont_ds 0.8 -cont_ds_max 1 -cont_max_steps 1 -cont_stab 0 -cont_max_correction ${k} -cont_monitor ${OF_CONT_TOL} -o jump_${k}.h5 -o_overwrite)
  set_tests_properties(cont_jump_${k}_run PROPERTIES FIXTURES_REQUIRED cont_fold FIXTURES_SETUP cont_jump_${k})
endforeach()
add_test(NAME cont_jump COMMAND ${OF_CCHECK} correction jump_0.05.h5 0.05 jump_1.h5)
set_tests_properties(cont_jump PROPERTIES FIXTURES_REQUIRED "cont_jump_1;cont_jump_0.05")

# a map that fails at a corrector's trial point refuses the step, with the integrator's message, instead of ending the
# run (the N = 256 switch off 5.507e5 aborted on a trial shape with a bond strain of 10): with -integ_max_strain 0.01
# below the start orbit's own strain (0.013 at mu = 2e5) every trial fails, the branch ends LOST with that diagnosis,
# the start point is written, and orbitcont exits 4 (a lost branch)
add_test(NAME cont_trial_failure COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/orbit_run.sh -e 4
  -r "step 2[.]500e-01 from mu = 2[.]000000e[+]05 refused [(]corrector 0 its, the map failed at 1 trial point[(]s[)], the last: time integration stopped at t = [0-9.e-]+: max bond strain 0[.]01[0-9]* exceeds -integ_max_strain 0[.]01 "
  -r "branch 0 LOST at mu = 200000[.]: the step fell below -cont_ds_min 0[.]0001 [(]the last refusal: the map failed" -r "Wrote branch to trial_failure[.]h5" -x "PETSC ERROR"
  -- ${OF_CONT} -N 32 -cont_restart fold.h5:0 -cont_reverse -cont_ds_max 0.25 -cont_max_steps 2 -cont_stab 0 -cont_monitor ${OF_CONT_TOL} -integ_max_strain 0.01 -o trial_failure.h5 -o_overwrite)
set_tests_properties(cont_trial_failure PROPERTIES FIXTURES_REQUIRED cont_fold)

# symmetry class of the special points (tools/branch_symmetry.py): the buckled S-shaped orbits and the straight one
# are point-symmetric (kappa(s) = -kappa(1 - s)); the fold's null vector and the transcritical branch point's keep
# that symmetry (at N = 256 in shape unknowns the +1 crossing at 5.5e5 breaks it: bench/RESULTS.md)
add_test(NAME cont_symmetry COMMAND sh -c "/usr/bin/python3 -c 'import h5py, numpy' 2> /dev/null || exit 77; /usr/bin/python3 ${OF_SRC}/tools/branch_symmetry.py --expect keeps fold.h5 && /usr/bin/python3 ${OF_SRC}/tools/branch_symmetry.py --expect keeps bp.h5")
set_tests_properties(cont_symmetry PROPERTIES FIXTURES_REQUIRED "cont_fold;cont_bp")

# the straight-rod figure script draws the committed tables (skipped without matplotlib), and branch_symmetry.py's
# orbit mode reproduces the N = 256 period-2 orbit's near-mirror periods from its kept file (|k1 + k0| / |k0| < 0.05)
add_test(NAME cont_plot_angles COMMAND sh -c "/usr/bin/python3 -c 'import matplotlib, numpy' 2> /dev/null || exit 77; /usr/bin/python3 ${OF_SRC}/tools/plot_angles.py -o angles.png --angles ${OF_SRC}/tests/data/straight-angles-n256.txt --thresholds ${OF_SRC}/tests/data/straight-thresholds-n32.txt ${OF_SRC}/tests/data/straight-thresholds-n64.txt && test -s angles.png")
# tools/evolve_returns.py (does an evolved period-2 orbit stay one?) on a synthetic 2-cycle with a known drift and turn
add_test(NAME cont_evolve_returns COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/evolve_returns_test.py)
# tools/orbit_table.py on the kept N = 256 period-2 orbits: the stable one at 8.4e5 (no multiplier outside, mirror
# defect 3.2 % as branch_symmetry.py finds) and the one at 7.0e5, unstable through its complex pair (2 outside)
add_test(NAME cont_orbit_table COMMAND sh -c "/usr/bin/python3 -c 'import h5py, numpy' 2> /dev/null || exit 77; /usr/bin/python3 ${OF_SRC}/tools/orbit_table.py ${OF_SRC}/tests/data/n256/shape-probe-8.4e5.h5 ${OF_SRC}/tests/data/n256/p2-orbit-7.0e5.h5 | tee orbit_table.txt && awk 'NR == 2 { a = ($5 == 2 && $7 > 0.03 && $7 < 0.034 && $10 == 0) } NR == 3 { b = ($5 == 2 && $10 == 2) } END { exit !(a && b) }' orbit_table.txt")
add_test(NAME cont_symmetry_p2 COMMAND sh -c "/usr/bin/python3 -c 'import h5py, numpy' 2> /dev/null || exit 77; /usr/bin/python3 ${OF_SRC}/tools/branch_symmetry.py ${OF_SRC}/tests/data/n256/shape-probe-8.4e5.h5 | tee p2sym.txt && awk '$1 == 1 && $2 == \"|\" { ok = ($3 < 1e-6 && $8 < 0.05) } END { exit !ok }' p2sym.txt")

# multipliers at every point: the straight branch at N = 32 below its branch point, three points, with SLEPc and
# with the dense monodromy (one EPS object serves the whole branch, and must not return an earlier point's pairs)
foreach(k eps dense)
  set(stab_args -stab_dense 0 -stab_eps_nev 3)
  if(k STREQUAL "dense")
    set(stab_args -stab_dense)
  endif()
  add_test(NAME cont_stab_${k}_run COMMAND ${OF_RUN} ${OF_CONT} -N 32 -mu 1.5e5 -orbit_guess straight -cont_ds 0.05
    -cont_max_steps 2 ${stab_args} -quiet -o stab_${k}.h5 -o_overwrite)
  set_tests_properties(cont_stab_${k}_run PROPERTIES FIXTURES_SETUP cont_stab_${k})
endforeach()
add_test(NAME cont_stab_eps COMMAND ${OF_CCHECK} multipliers stab_eps.h5 stab_dense.h5)
set_tests_properties(cont_stab_eps PROPERTIES FIXTURES_REQUIRED "cont_stab_eps;cont_stab_dense")

# period doubling and the switch onto the period-2 branch: from point 17 of tests/data/pd32-branch.h5 (README there)
# one step crosses the doubling at mu ~ 1.2254e6; the period-2 branch's first point (amplitude along the -1
# eigenvector fixed, mu free, on the period-1 map applied twice) must not be a period-1 orbit (re-integrated over one
# period), must emanate from the doubling and is continued for one step (cont_check.sh pd)
add_test(NAME cont_pd_run COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/orbit_run.sh -r "period-2 point at mu = [0-9.e+]+, [|]F.1[(]x[)] - x[|] = [0-9.e+-]+ [|]x[|]: not a period-p orbit"
  -r "branch 1 \\(period 2\\) from the period doubling" -r "symmetry: the critical vector keeps the orbit's point symmetry \\(defects [0-9.e-]+, [0-9.e-]+\\)$" -- ${OF_CONT} -N 32 -cont_restart ${CMAKE_CURRENT_SOURCE_DIR}/data/pd32-branch.h5:17
  -cont_ds_max 0.15 -cont_max_steps 1 -cont_max_branches 2 -cont_switch -stab_dense -quiet
  ${OF_CONT_TOL} -o pd.h5 -o_overwrite)
set_tests_properties(cont_pd_run PROPERTIES FIXTURES_SETUP cont_pd)
add_test(NAME cont_pd COMMAND ${OF_CCHECK} pd pd.h5)
set_tests_properties(cont_pd PROPERTIES FIXTURES_REQUIRED cont_pd)
# a branch that runs along one of a -cont_known file stops there: restarted from point 10 of the test branch with that
# file as known, the second step lies on its segment 12-13 (JoinsBranch; that a branch crossing another at a branch
# point goes on is checked by cont_bp_switch, whose new branch leaves the crossing)
add_test(NAME cont_known COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/orbit_run.sh
  -r "branch 0 joins branch 0 of .*pd32-branch.h5 between its points 1[0-9] and 1[0-9] at mu = [0-9.e+]+: stopped"
  -- ${OF_CONT} -N 32 -cont_restart ${CMAKE_CURRENT_SOURCE_DIR}/data/pd32-branch.h5:10 -cont_known ${CMAKE_CURRENT_SOURCE_DIR}/data/pd32-branch.h5
  -cont_max_steps 4 -cont_stab 0 -quiet ${OF_CONT_TOL} -o known.h5 -o_overwrite)
# orbitfind confirms the period-2 start independently: with -p 2 -orbit_legs 2 from that point at its mu, Newton
# converges at once with minimal period 2; with -orbit_legs 1 (another map in curvature unknowns) it does not start
# there (tests/pd_orbitfind.sh)
add_test(NAME cont_pd_orbitfind COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/pd_orbitfind.sh ${OF_BIN}/orbitfind pd.h5 3 -orbit_space curvature -N 32
  -integ_ts_rtol 1e-9 -integ_ts_atol 1e-11 -orbit_rtol 1e-6)
set_tests_properties(cont_pd_orbitfind PROPERTIES FIXTURES_REQUIRED cont_pd)
# the same switch from a doubling located 6x more precisely (-cont_locate_tol 1e-6: a switch by Newton at fixed mu
# fails there, bench/RESULTS.md)
add_test(NAME cont_pd_precise_run COMMAND ${OF_RUN} ${OF_CONT} -N 32 -cont_restart ${CMAKE_CURRENT_SOURCE_DIR}/data/pd32-branch.h5:17
  -cont_ds_max 0.15 -cont_max_steps 1 -cont_max_branches 2 -cont_switch -cont_locate_tol 1e-6 -stab_dense -quiet ${OF_CONT_TOL} -o pd_precise.h5 -o_overwrite)
set_tests_properties(cont_pd_precise_run PROPERTIES FIXTURES_SETUP cont_pd_precise)
add_test(NAME cont_pd_precise COMMAND ${OF_CCHECK} pd pd_precise.h5)
set_tests_properties(cont_pd_precise PROPERTIES FIXTURES_REQUIRED cont_pd_precise)
# a restart from the period-2 branch's start (point 3, legs 2: the period-1 map applied twice) continues it
# identically (cont_check.sh restart)
add_test(NAME cont_pd_restart_run COMMAND ${OF_RUN} ${OF_CONT} -N 32 -p 2 -cont_restart pd.h5:3 -cont_ds_max 0.15 -cont_max_steps 1
  -stab_dense -quiet ${OF_CONT_TOL} -o pd_restart.h5 -o_overwrite)
set_tests_properties(cont_pd_restart_run PROPERTIES FIXTURES_REQUIRED cont_pd FIXTURES_SETUP cont_pd_restart)
add_test(NAME cont_pd_restart COMMAND ${OF_CCHECK} restart pd.h5 pd_restart.h5 3 1)
set_tests_properties(cont_pd_restart PROPERTIES FIXTURES_REQUIRED cont_pd_restart)
# a restart at a located branch point or period doubling with -cont_switch follows the branch that leaves it, the
# same branch (to the last bit) as the run that located it: the straight branch off bp.h5's branch point (point 2), the
# period-2 branch off pd.h5's doubling (point 1); without -cont_switch such a restart is refused (cont_err_restart_located)
add_test(NAME cont_switch_restart_bp_run COMMAND ${OF_RUN} ${OF_CONT} -N 32 -cont_restart bp.h5:2 -cont_ds_max 0.25 -cont_max_steps 2
  -cont_switch -cont_max_branches 1 -stab_dense -quiet ${OF_CONT_TOL} -o switch_bp.h5 -o_overwrite)
set_tests_properties(cont_switch_restart_bp_run PROPERTIES FIXTURES_REQUIRED cont_bp FIXTURES_SETUP cont_switch_bp)
add_test(NAME cont_switch_restart_bp COMMAND ${OF_CCHECK} switch bp.h5 switch_bp.h5 2 3)
set_tests_properties(cont_switch_restart_bp PROPERTIES FIXTURES_REQUIRED cont_switch_bp)
add_test(NAME cont_switch_restart_pd_run COMMAND ${OF_RUN} ${OF_CONT} -N 32 -cont_restart pd.h5:1 -cont_ds_max 0.15 -cont_max_steps 1
  -cont_switch -cont_max_branches 1 -stab_dense -quiet ${OF_CONT_TOL} -o switch_pd.h5 -o_overwrite)
set_tests_properties(cont_switch_restart_pd_run PROPERTIES FIXTURES_REQUIRED cont_pd FIXTURES_SETUP cont_switch_pd)
add_test(NAME cont_switch_restart_pd COMMAND ${OF_CCHECK} switch pd.h5 switch_pd.h5 1 2)
set_tests_properties(cont_switch_restart_pd PROPERTIES FIXTURES_REQUIRED cont_switch_pd)

# the bifurcation diagram script draws the fold and pd runs, and reads the fold run from its table as from its file
# (skipped without python3-matplotlib/h5py)
add_test(NAME cont_plot COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/plot_check.sh ${OF_SRC} fold.h5 pd.h5)
set_tests_properties(cont_plot PROPERTIES FIXTURES_REQUIRED "cont_fold;cont_pd")
# orbitfind files drawn as single orbits, stable or not by their multipliers: the kept N = 256 period-2 orbits at
# 7.0e5 (a complex pair at |m| 1.094) and 7.6e5 (all inside)
add_test(NAME cont_plot_orbits COMMAND sh -c "/usr/bin/python3 -c 'import h5py, matplotlib' 2> /dev/null || exit 77; out=$(/usr/bin/python3 ${OF_SRC}/examples/plot_branch.py ${OF_SRC}/tests/data/n256/p2-orbit-7.0e5.h5 ${OF_SRC}/tests/data/n256/p2-orbit-7.6e5.h5 --mu-range 6.5e5 8e5 --title orbits -o orbits.png) || exit 1; echo \"$out\"; echo \"$out\" | grep -q 'p2-orbit-7.0e5.h5: one orbit at mu 700000, unstable' && echo \"$out\" | grep -q 'p2-orbit-7.6e5.h5: one orbit at mu 760000, stable' && test -s orbits.png")

# two starts over 2 ranks == 1 rank, bitwise
add_test(NAME cont_mpi COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cont_mpi.sh ${OF_CONT} -N 16 -mu 1e5 -cont_starts straight,mode:2
  -orbit_guess_amplitude 1 -cont_max_steps 2 -cont_stab 0 -quiet)

# -help lists the continuation's options and exits 0 without computing (no -o needed)
add_test(NAME cont_help COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/orbit_run.sh -r "-cont_ds <0.05" -r "-cont_switch" -r "-stab_dense"
  -x "PETSC ERROR" -- ${OF_CONT} -help -N 8)

# error paths
add_test(NAME cont_err_direction COMMAND ${OF_ERR} "-cont_direction 2: must be 1 or -1" ${OF_CONT} -N 8 -cont_direction 2 -o e.h5)
add_test(NAME cont_err_ds COMMAND ${OF_ERR} "-cont_ds 0.05 -cont_ds_min 1. -cont_ds_max 0.1: need 0 < ds_min <= ds_max and ds > 0"
  ${OF_CONT} -N 8 -cont_ds_min 1 -cont_ds_max 0.1 -o e.h5)
add_test(NAME cont_err_no_output COMMAND ${OF_ERR} "-o <branch.h5> is required" ${OF_CONT} -N 8)
add_test(NAME cont_err_restart_range COMMAND ${OF_ERR} "-cont_restart fold.h5:99: point 99 out of range" ${OF_CONT} -N 32
  -cont_restart fold.h5:99 -o e.h5)
add_test(NAME cont_err_restart_N COMMAND ${OF_ERR} "the file's orbits have 30 unknowns, this run 14: pass the file's -N/-orbit_space"
  ${OF_CONT} -N 16 -cont_restart fold.h5:1 -o e.h5)
add_test(NAME cont_err_known_N COMMAND ${OF_ERR} "-cont_known ${CMAKE_CURRENT_SOURCE_DIR}/data/pd32-branch.h5: the file's orbits have 30 unknowns, this run 14: pass the file's -N/-orbit_space"
  ${OF_CONT} -N 16 -mu 2e5 -cont_known ${CMAKE_CURRENT_SOURCE_DIR}/data/pd32-branch.h5 -o e.h5)
add_test(NAME cont_err_max_correction COMMAND ${OF_ERR} "-cont_max_correction 0.: must be in (0, 1]" ${OF_CONT} -N 8 -cont_max_correction 0 -o e.h5)
add_test(NAME cont_err_exists COMMAND ${OF_ERR} "-o fold.h5: the file exists; pass -o_overwrite to replace it" ${OF_CONT} -N 8 -o fold.h5)
add_test(NAME cont_err_restart_located COMMAND ${OF_ERR} "-cont_restart bp.h5:2: point 2 is a located branch point, not a continuation step: restart from a regular point, or pass -cont_switch to follow the branch that leaves it"
  ${OF_CONT} -N 32 -cont_restart bp.h5:2 -o e.h5)
set_tests_properties(cont_err_restart_located PROPERTIES FIXTURES_REQUIRED cont_bp)
set_tests_properties(cont_err_restart_range cont_err_restart_N cont_err_exists PROPERTIES FIXTURES_REQUIRED cont_fold)

set_tests_properties(cont_stab_eps_run cont_stab_dense_run cont_stab_eps cont_fold_run cont_fold cont_locate_monitor cont_restart_run cont_restart cont_reverse_run cont_reverse cont_bp_run cont_bp cont_bp_switch cont_turn cont_turn_straight cont_jump_1_run cont_jump_0.05_run cont_jump cont_trial_failure cont_fd_refine cont_tangent_unstable cont_tangent_secant_run cont_tangent_secant cont_symmetry cont_plot_angles cont_evolve_returns cont_orbit_table cont_symmetry_p2 cont_pd_run cont_pd cont_known cont_pd_orbitfind cont_pd_precise_run cont_pd_precise cont_pd_restart_run cont_pd_restart cont_switch_restart_bp_run cont_switch_restart_bp cont_switch_restart_pd_run cont_switch_restart_pd cont_err_restart_located cont_plot cont_plot_orbits cont_help cont_mpi cont_err_direction cont_err_ds cont_err_no_output
  cont_err_restart_range cont_err_restart_N cont_err_known_N cont_err_max_correction cont_err_exists PROPERTIES LABELS cont TIMEOUT 600 SKIP_RETURN_CODE 77
  WORKING_DIRECTORY ${OF_CDIR})
