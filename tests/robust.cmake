# No lost work and clear errors (issue 33; LABELS robust): outputs checked before any work and a fallback file when
# the final write fails (output_check.sh), one error line for unreadable input files, 64-bit count options.
set(OF_OCHECK ${CMAKE_CURRENT_SOURCE_DIR}/output_check.sh)
foreach(c nodir readonly exists full)
  add_test(NAME robust_output_${c} COMMAND ${OF_OCHECK} ${c} ${OF_BIN})
  set_tests_properties(robust_output_${c} PROPERTIES LABELS "robust" TIMEOUT 120 SKIP_RETURN_CODE 77)
endforeach()
# unreadable input files: one line on stderr naming the option, the file and what is wrong (input_check.sh)
add_test(NAME robust_input_files COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/input_check.sh ${OF_BIN})
set_tests_properties(robust_input_files PROPERTIES LABELS "robust" TIMEOUT 120)
# count options parsed in 64 bits: a value beyond the PetscInt range is refused with the option, the value and the
# limit, as is a product of counts beyond it; so are the counts inside option values (-orbit_guess evolve:<n> and
# mode:<k>, -cont_restart <file>:<point>), which a 32-bit parse wrapped to 1 and 0
set(OF_ROBUST_ERR
  "periods_3e9|orbitevolve: error: -periods 3000000000: out of range: an integer option is at most 2147483647 (and at least -2147483648)|${OF_BIN}/orbitevolve|-N|8|-periods|3000000000"
  "periods_1e11|orbitevolve: error: -periods 1e11: out of range: an integer option is at most 2147483647 (and at least -2147483648)|${OF_BIN}/orbitevolve|-N|8|-periods|1e11"
  "periods_strobe|orbitevolve: error: -periods 100000000 -strobe 100: 10000000000 snapshots, more than the 2147483646 a run can count|${OF_BIN}/orbitevolve|-N|8|-periods|100000000|-strobe|100"
  "p_negative_huge|orbitfind: error: -p -5000000000: out of range: an integer option is at most 2147483647 (and at least -2147483648)|${OF_BIN}/orbitfind|-N|8|-p|-5000000000"
  "N_huge|orbitcont: error: -N 99999999999: out of range|${OF_BIN}/orbitcont|-N|99999999999|-orbit_guess|straight"
  "sweep_periods|orbitsweep: error: -sweep_periods 4294967296: out of range|${OF_BIN}/orbitsweep|-sweep_points|1e5,1|-sweep_periods|4294967296|-sweep_dir|robust_e.d"
  "sweep_product|orbitsweep: error: -sweep_periods 2000000000 -sweep_strobe 4: 8000000000 snapshots|${OF_BIN}/orbitsweep|-sweep_points|1e5,1|-sweep_periods|2000000000|-sweep_dir|robust_e.d"
  "tracers_huge|orbitevolve: error: -tracers_circles 1e10: out of range|${OF_BIN}/orbitevolve|-N|8|-tracers_circles|1e10"
  "guess_evolve|orbitfind: error: -orbit_guess evolve:4294967297: out of range: evolve:<n> is at most 357913940 periods at -N 8|${OF_BIN}/orbitfind|-N|8|-orbit_guess|evolve:4294967297"
  "guess_mode|orbitfind: error: -orbit_guess mode:4294967297: out of range: mode:<k> is at most 2147483647|${OF_BIN}/orbitfind|-N|8|-orbit_guess|mode:4294967297"
  "restart_point|orbitcont: error: -cont_restart ${CMAKE_CURRENT_SOURCE_DIR}/data/pd32-branch.h5:4294967296: point 4294967296 out of range|${OF_BIN}/orbitcont|-N|32|-orbit_space|curvature|-cont_restart|${CMAKE_CURRENT_SOURCE_DIR}/data/pd32-branch.h5:4294967296")
foreach(e ${OF_ROBUST_ERR})
  string(REPLACE "|" ";" parts "${e}")
  list(GET parts 0 tag)
  list(GET parts 1 msg)
  list(SUBLIST parts 2 -1 args)
  add_test(NAME robust_count_${tag} COMMAND ${OF_ERR} "${msg}" ${args} -o robust_count_${tag}.h5)
  set_tests_properties(robust_count_${tag} PROPERTIES LABELS "robust" TIMEOUT 60 WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endforeach()
# SIGINT/SIGTERM: orbitfind writes its best iterate, orbitcont stops with its branch file complete (also within a
# corrector's Newton iterations and in its starting orbit's), orbitsweep saves its point as partial (a rerun continues
# it); exit 128 + signal (signal_check.sh)
foreach(c orbitfind orbitcont orbitcont_newton orbitsweep)
  add_test(NAME robust_signal_${c} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/signal_check.sh ${c} ${OF_BIN})
  set_tests_properties(robust_signal_${c} PROPERTIES LABELS "robust" TIMEOUT 180)
endforeach()
# orbitevolve's streamed output: a run killed (SIGKILL) at a random time leaves a file valid up to its last flush,
# bitwise equal to the uninterrupted run, and a restart from it continues bitwise; SIGTERM flushes (stream_check.sh)
add_test(NAME robust_stream_kill COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/stream_check.sh ${OF_BIN})
set_tests_properties(robust_stream_kill PROPERTIES LABELS "robust" TIMEOUT 120 SKIP_RETURN_CODE 77)
# orbitevolve's streamed output scales: memory flat from 10 001 to 40 001 snapshots, the bytes written O(file size +
# a constant per flush) (no rewrite at checkpoints), the flushes' time at the default checkpoint interval scaled to
# 200 001 snapshots at most 5 s,
# -progress a line every 5 s (stream_scale_check.sh)
add_test(NAME robust_stream_scale COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/stream_scale_check.sh ${OF_BIN})
set_tests_properties(robust_stream_scale PROPERTIES LABELS "robust" TIMEOUT 180)
# -malloc_dump: no PETSc allocation left at the end of each program, on normal runs, restarts and reruns, and on
# error exits: bad option values, unreadable input files of -orbit_guess, -init and -cont_restart, SIGTERM
add_test(NAME robust_malloc_dump COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/malloc_dump_check.sh ${OF_BIN})
set_tests_properties(robust_malloc_dump PROPERTIES LABELS "robust" TIMEOUT 120)
# a streamed orbitevolve run whose file meets a size limit (disk full without root: prlimit): one error line, exit 67,
# and the file keeps every snapshot flushed before, bitwise, readable with h5py; the failed flush's snapshots are
# bitwise in the fallback file the message names (stream_full_check.sh)
add_test(NAME robust_stream_full COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/stream_full_check.sh ${OF_BIN})
set_tests_properties(robust_stream_full PROPERTIES LABELS "robust" TIMEOUT 120 SKIP_RETURN_CODE 77)
# tracer runs stream like the trajectory: memory flat from 20 to 80 periods of 1000 tracers (-memory_view), chunked
# appendable /tracers tables, a flush per snapshot = one flush bitwise, SIGTERM keeps consistent rows and a restart
# continues them bitwise (tracer_stream_check.sh)
add_test(NAME robust_stream_tracers COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tracer_stream_check.sh ${OF_BIN})
set_tests_properties(robust_stream_tracers PROPERTIES LABELS "robust;tracer" TIMEOUT 180 SKIP_RETURN_CODE 77)
