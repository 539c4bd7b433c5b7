# Passive tracers (paper Sec. III D): the unit test (velocity against a direct stokeslet sum, far-field decay,
# convergence order), orbitevolve runs with tracers checked by tracer_check.sh (h5py), a run without tracer
# options (no /tracers group, trajectory bitwise equal to the run with tracers), error paths. LABELS tracer.
set(OF_TRCHECK ${CMAKE_CURRENT_SOURCE_DIR}/tracer_check.sh)
set(OF_TRDIR ${CMAKE_CURRENT_BINARY_DIR}/tracer_runs)
file(MAKE_DIRECTORY ${OF_TRDIR})

orbitfind_unit_test(test_tracer LABELS tracer TIMEOUT 120)

function(tracer_test name)
  add_test(NAME ${name} COMMAND ${ARGN})
  set_tests_properties(${name} PROPERTIES LABELS "tracer" TIMEOUT 120 SKIP_RETURN_CODE 77 WORKING_DIRECTORY ${OF_TRDIR})
endfunction()

tracer_test(tracer_schema ${OF_TRCHECK} schema ${OF_RUN} ${OF_BIN}/orbitevolve)
tracer_test(tracer_passive ${OF_TRCHECK} passive ${OF_RUN} ${OF_BIN}/orbitevolve)
tracer_test(tracer_probe_only ${OF_TRCHECK} probe ${OF_RUN} ${OF_BIN}/orbitevolve)
tracer_test(tracer_restart ${OF_TRCHECK} restart ${OF_RUN} ${OF_BIN}/orbitevolve)
tracer_test(tracer_scene ${OF_TRCHECK} scene ${OF_RUN} ${OF_BIN}/orbitevolve ${OF_SRC}/options/tracers.opts)
tracer_test(tracer_bench_split ${OF_TRCHECK} bench ${OF_RUN} ${OF_BIN}/orbitevolve ${OF_SRC}/tools/tracers.sh)

# Error paths: exact message, non-zero exit, no output file ("tag|message|args...")
set(OF_TRERR
  "circles_negative|-tracers_circles -1: must be in [0, 10000] (0: no tracers)|-tracers_circles|-1"
  "per_circle0|-tracers_per_circle 0: must be in [1, 1000000]|-tracers_circles|2|-tracers_per_circle|0"
  "too_many|-tracers_circles 10000 x -tracers_per_circle 1000: at most 1000000 tracers|-tracers_circles|10000|-tracers_per_circle|1000"
  "radius_min0|-tracers_radius_min 0.: must be a finite number > 0|-tracers_circles|2|-tracers_radius_min|0"
  "radius_max_small|-tracers_radius_max 0.1: must be finite and >= -tracers_radius_min 0.2|-tracers_circles|2|-tracers_radius_min|0.2|-tracers_radius_max|0.1"
  "start_negative|-tracers_start_period -1: must be >= 0|-tracers_circles|2|-tracers_start_period|-1"
  "start_late|-tracers_start_period 2: must be < -periods 2 (the tracers would never move)|-tracers_circles|2|-tracers_start_period|2|-periods|2"
  "probe_two|-tracers_probe: needs 3 finite values x,y,z (got 2)|-tracers_probe|0,1"
  "center_one|-tracers_center: needs 2 finite values x,y (got 1)|-tracers_circles|1|-tracers_center|0.5"
  "probe_rate0|-tracers_probe_rate 0: must be in [1, 100000]|-tracers_circles|1|-tracers_probe_rate|0")
foreach(e ${OF_TRERR})
  string(REPLACE "|" ";" parts "${e}")
  list(GET parts 0 tag)
  list(GET parts 1 msg)
  list(SUBLIST parts 2 -1 args)
  tracer_test(tracer_error_${tag} ${OF_ERR} "${msg}" ${OF_BIN}/orbitevolve -N 8 ${args} -o tracer_error_${tag}.h5)
endforeach()

# Steady shear (Liu et al. comparison): the scene on both sides of the buckling threshold and the figure command;
# the scene file itself made tiny through evolve_check.sh (its values are what ran)
tracer_test(tracer_steady_shear ${CMAKE_CURRENT_SOURCE_DIR}/tracer_steady_shear.sh ${OF_RUN} ${OF_BIN}/orbitevolve ${OF_SRC}/options/steady-shear-liu.opts ${OF_SRC}/examples/steady_shear.py)
add_test(NAME evolve_scene_steady-shear-liu COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/evolve_check.sh scene ${OF_RUN} ${OF_BIN}/orbitevolve ${OF_SRC}/options/steady-shear-liu.opts -N 12 -periods 1 -strobe 2)
set_tests_properties(evolve_scene_steady-shear-liu PROPERTIES LABELS "evolve;tracer" TIMEOUT 120 SKIP_RETURN_CODE 77 WORKING_DIRECTORY ${OF_TRDIR})
