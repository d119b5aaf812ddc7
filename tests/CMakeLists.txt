# Tests mirror the source tree: tests/<module>/test_<file>.cpp tests <module>/src/<file>.cpp.
# fracture_add_test(NAME SOURCES ... LIBS ...) builds one GoogleTest executable and registers
# its tests with CTest. Labels: the module name; "slow" for anything over a few seconds.
function(fracture_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  fracture_set_warnings(${name})
  gtest_discover_tests(${name} PROPERTIES LABELS "${ARG_LABELS}" DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(solver)
add_subdirectory(mesher)
add_subdirectory(output)
add_subdirectory(pipeline)
