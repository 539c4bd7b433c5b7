# Unit tests (programs that check properties and exit non-zero on failure) and regression runs of the drivers.
foreach(t test_model)
  add_executable(${t} ${t}.c)
  target_link_libraries(${t} PRIVATE orbitfind)
  target_include_directories(${t} PRIVATE ${CMAKE_SOURCE_DIR}/include)
  add_test(NAME ${t} COMMAND ${t})
endforeach()
