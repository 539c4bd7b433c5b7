# Test suite. Unit tests are programs that check properties with stated tolerances and exit non-zero on failure;
# driver runs go through run_checked.sh (fails on unused options) and expect_error.sh (error paths: non-zero
# exit and the exact message). Each area keeps its tests in its own .cmake file.
set(OF_BIN ${CMAKE_BINARY_DIR})
set(OF_SRC ${CMAKE_SOURCE_DIR})
set(OF_RUN ${CMAKE_CURRENT_SOURCE_DIR}/run_checked.sh)
set(OF_ERR ${CMAKE_CURRENT_SOURCE_DIR}/expect_error.sh)

# orbitfind_unit_test(name [LABELS l1;l2] [ARGS ...]): tests/<name>.c linked with the library
function(orbitfind_unit_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "LABELS;ARGS" ${ARGN})
  add_executable(${name} ${name}.c)
  target_link_libraries(${name} PRIVATE orbitfind)
  add_test(NAME ${name} COMMAND ${OF_RUN} $<TARGET_FILE:${name}> ${T_ARGS})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 600)
  endif()
  set_tests_properties(${name} PROPERTIES LABELS "unit;${T_LABELS}" TIMEOUT ${T_TIMEOUT} SKIP_RETURN_CODE 77
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endfunction()

orbitfind_unit_test(test_model LABELS model)
file(GLOB OF_TEST_AREAS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(area ${OF_TEST_AREAS})
  include(${area})
endforeach()
