# Time evolution: integrator and io unit tests, orbitevolve driver runs with their output checked (evolve_check.sh,
# h5py), error paths with their exact messages, and every orbitevolve scene of options/ made tiny. LABELS evolve.
# Driver runs work in build/tests/evolve_runs; each script run makes its own subfolder there.
set(OF_EVOLVE ${OF_BIN}/orbitevolve)
set(OF_EVCHECK ${CMAKE_CURRENT_SOURCE_DIR}/evolve_check.sh)
set(OF_EVDIR ${CMAKE_CURRENT_BINARY_DIR}/evolve_runs)
file(MAKE_DIRECTORY ${OF_EVDIR})

orbitfind_unit_test(test_integrator LABELS evolve TIMEOUT 300)
orbitfind_unit_test(test_io LABELS evolve TIMEOUT 60)

# The frozen replay reproduces the adaptive run bitwise (the step sizes actually taken are recorded).
add_test(NAME test_integrator_frozen_bitwise COMMAND ${OF_RUN} $<TARGET_FILE:test_integrator> -test_frozen_only -test_frozen_tol 0)
set_tests_properties(test_integrator_frozen_bitwise PROPERTIES LABELS "unit;evolve" TIMEOUT 60
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

# evolve_test(name COMMAND ...): a driver test in evolve_runs
function(evolve_test name)
  cmake_parse_arguments(E "" "" "COMMAND;FIXTURES" ${ARGN})
  add_test(NAME ${name} COMMAND ${E_COMMAND})
  set_tests_properties(${name} PROPERTIES LABELS "evolve" TIMEOUT 120 SKIP_RETURN_CODE 77 WORKING_DIRECTORY ${OF_EVDIR})
  if(E_FIXTURES)
    set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED "${E_FIXTURES}")
  endif()
endfunction()

# The run header names the dense LU's OpenBLAS kernels (and the OPENBLAS_CORETYPE hint on AVX-512 CPUs)
evolve_test(evolve_header_blas COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/blas_header.sh ${OF_RUN} ${OF_EVOLVE})

# Output schema and numbers; restart == uninterrupted (bitwise)
evolve_test(evolve_layout COMMAND ${OF_EVCHECK} layout ${OF_RUN} ${OF_EVOLVE})
evolve_test(evolve_restart COMMAND ${OF_EVCHECK} restart ${OF_RUN} ${OF_EVOLVE} 2)
# Snapshot times come from a global index j T/m, so a restart at any snapshot is bitwise too (strobe 10).
evolve_test(evolve_restart_strobe10 COMMAND ${OF_EVCHECK} restart ${OF_RUN} ${OF_EVOLVE} 10)

# Error paths ("tag|message|args..." with | between the arguments): exact message, non-zero exit, and no output
# file (expect_error.sh checks that -o FILE is neither created nor changed and that no FILE.tmp.* is left)
add_test(NAME evolve_fixture COMMAND ${OF_RUN} ${OF_EVOLVE} -N 12 -mu 1e5 -periods 1 -strobe 2 -quiet -o_overwrite -o evolve_fixture.h5)
set_tests_properties(evolve_fixture PROPERTIES LABELS "evolve" FIXTURES_SETUP evolve_file WORKING_DIRECTORY ${OF_EVDIR} TIMEOUT 60)

set(OF_EVERR
  "N2|-N 2: the number of beads must be in [3, 100000]|-N|2"
  "mu0|-mu 0.: the elastoviscous number must be a finite number > 0|-mu|0"
  "mu_negative|-mu -1.: the elastoviscous number must be a finite number > 0|-mu|-1"
  "sigma0|-sigma 0.: the frequency must be a finite number > 0|-sigma|0"
  "K0|-K 0.: the stretching stiffness must be a finite number > 0|-K|0"
  "flow_bogus|Unknown option bogus for -flow. Available options: periodic steady extension none|-flow|bogus"
  "periods0|-periods 0: must be >= 1|-periods|0"
  "strobe0|-strobe 0: must be >= 1|-strobe|0"
  "checkpoint0|-checkpoint_interval 0.: must be > 0|-checkpoint_interval|0"
  "dt0_zero|-integ_dt0 0.: must be a finite number > 0|-N|8|-integ_dt0|0"
  "init_bogus|-init bogus: must be straight or file:<path.h5>[:snapshot]|-N|8|-init|bogus"
  "init_missing|cannot read file missing.h5 (missing or unreadable)|-N|8|-init|file:missing.h5"
  "budget|before the end time: CONVERGED_ITS (step budget -integ_ts_max_steps exhausted?)|-N|12|-integ_ts_max_steps|10"
  "frame_bogus|Unknown option bogus for -integ_frame. Available options: lab corotating auto|-N|8|-integ_frame|bogus"
  "frame_dim3|-integ_frame corotating: planar only (-dim 2), not -dim 3|-N|8|-dim|3|-integ_frame|corotating"
  "frame_device_step|-integ_frame corotating: the step matrix is assembled on the CPU only, use -integ_jacobian_type cpu (or -integ_frame lab)|-N|8|-integ_frame|corotating|-integ_jacobian_type|cuda|-integ_jacobian_emulate")
foreach(e ${OF_EVERR})
  string(REPLACE "|" ";" parts "${e}")
  list(GET parts 0 tag)
  list(GET parts 1 msg)
  list(SUBLIST parts 2 -1 args)
  evolve_test(evolve_error_${tag} COMMAND ${OF_ERR} "${msg}" ${OF_EVOLVE} ${args} -o evolve_error_${tag}.h5)
endforeach()
evolve_test(evolve_error_no_output COMMAND ${OF_ERR} "-o: an output file name is required (e.g. -o run.h5)" ${OF_EVOLVE} -N 8)
# messages with ';' or an unbalanced '[' cannot travel through a CMake list: add_test() with quoted arguments
add_test(NAME evolve_error_output_exists
  COMMAND ${OF_ERR} "-o evolve_fixture.h5: the file exists; pass -o_overwrite to replace it" ${OF_EVOLVE} -N 12 -o evolve_fixture.h5)
add_test(NAME evolve_error_init_other_N
  COMMAND ${OF_ERR} "evolve_fixture.h5 has N = 12, dim = 2 but this run has -N 8 -dim 2: pass the file's -N/-dim" ${OF_EVOLVE} -N 8 -init file:evolve_fixture.h5 -o evolve_error_init_other_N.h5)
add_test(NAME evolve_error_init_out_of_range
  COMMAND ${OF_ERR} "file:evolve_fixture.h5:3: snapshot 3 out of range [-3, 3)" ${OF_EVOLVE} -N 12 -init file:evolve_fixture.h5:3 -o evolve_error_init_out_of_range.h5)
# negative k: the message names k + rows (-1), not the -4 that was asked for, so only its prefix is checked
add_test(NAME evolve_error_init_out_of_range_negative
  COMMAND ${OF_ERR} "file:evolve_fixture.h5:-4: snapshot" ${OF_EVOLVE} -N 12 -init file:evolve_fixture.h5:-4 -o evolve_error_init_out_of_range_negative.h5)
set_tests_properties(evolve_error_output_exists evolve_error_init_other_N evolve_error_init_out_of_range evolve_error_init_out_of_range_negative
  PROPERTIES LABELS "evolve" TIMEOUT 60 FIXTURES_REQUIRED evolve_file WORKING_DIRECTORY ${OF_EVDIR})
evolve_test(evolve_error_init_nan COMMAND ${OF_EVCHECK} nan ${OF_ERR} ${OF_EVOLVE})

# Every orbitevolve scene of options/, made tiny (later options override the file's), output checked
foreach(scene buckling-extension phase-complex-transient phase-complex phase-periodic-buckling phase-two-period relaxation steady-shear)
  evolve_test(evolve_scene_${scene} COMMAND ${OF_EVCHECK} scene ${OF_RUN} ${OF_EVOLVE} ${OF_SRC}/options/${scene}.opts -N 12 -periods 1 -strobe 2)
endforeach()
evolve_test(evolve_scene_paper-cashkarp COMMAND ${OF_EVCHECK} scene ${OF_RUN} ${OF_EVOLVE} ${OF_SRC}/options/paper-cashkarp.opts -N 12 -periods 1 -strobe 2)

# -help lists the model's, the integrator's and the tracers' options and exits 0 without -o
add_test(NAME evolve_help COMMAND ${OF_EVOLVE} -help)
set_tests_properties(evolve_help PROPERTIES LABELS "evolve" TIMEOUT 30
  PASS_REGULAR_EXPRESSION "-integ_ts_type.*-tracers_"
  FAIL_REGULAR_EXPRESSION "PETSC ERROR")
