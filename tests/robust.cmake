# No lost work and clear errors (issue 33; LABELS robust): outputs checked before any work and a fallback file when
# the final write fails (output_check.sh), one error line for unreadable input files, 64-bit count options.
set(OF_OCHECK ${CMAKE_CURRENT_SOURCE_DIR}/output_check.sh)
foreach(c nodir readonly full)
  add_test(NAME robust_output_${c} COMMAND ${OF_OCHECK} ${c} ${OF_BIN})
  set_tests_properties(robust_output_${c} PROPERTIES LABELS "robust" TIMEOUT 120 SKIP_RETURN_CODE 77)
endforeach()
# unreadable input files: one line on stderr naming the option, the file and what is wrong (input_check.sh)
add_test(NAME robust_input_files COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/input_check.sh ${OF_BIN})
set_tests_properties(robust_input_files PROPERTIES LABELS "robust" TIMEOUT 120)
