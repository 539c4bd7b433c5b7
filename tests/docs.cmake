# The documentation (tools/check_links.py): every relative link of a tracked .md names a tracked file (and an
# existing heading for a #fragment), tables render (cells per row, a blank line after), and no .md line is longer
# than 120 characters. Every script answers --help through argparse (tests/help_check.sh).
add_test(NAME docs_links COMMAND /usr/bin/python3 ${OF_SRC}/tools/check_links.py --width 120 ${OF_SRC})
set_tests_properties(docs_links PROPERTIES LABELS "docs" TIMEOUT 60)
add_test(NAME docs_script_help COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/help_check.sh ${OF_SRC})
set_tests_properties(docs_script_help PROPERTIES LABELS "docs" TIMEOUT 300 SKIP_RETURN_CODE 77)
# Every option that src/ and include/ read is listed by the -help of each program that reads it
# (tests/help_check.sh --programs: the reads found in the sources, the programs' call graphs, their -help).
add_test(NAME docs_program_help COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/help_check.sh --programs ${OF_SRC} ${OF_BIN})
set_tests_properties(docs_program_help PROPERTIES LABELS "docs" TIMEOUT 300 SKIP_RETURN_CODE 77)
