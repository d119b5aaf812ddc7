# Tests mirror the source tree: tests/<module>/test_<file>.cpp tests <module>/src/<file>.cpp.
# fracture_add_test(NAME SOURCES ... LIBS ... LABELS ... [ONE_PROCESS]) builds one GoogleTest
# executable and registers its tests with CTest, each test its own process (so they run in
# parallel), or with ONE_PROCESS the whole executable as one CTest test: for suites whose tests
# share an expensive fixture (SetUpTestSuite), which would otherwise be rebuilt in every process.
# Labels: the module name; "slow" for anything over a few seconds (the sanitizer pass skips it);
# "long" for the integration tests of a second or more that the sanitizer pass still runs. The
# quick suite, `ctest -LE "slow|long"`, is what a change is checked with before the whole suite
# (README). LONG "Suite.Test" ... marks single tests of an executable "long" (a second
# gtest_discover_tests over them, by TEST_FILTER).
function(fracture_add_test name)
  cmake_parse_arguments(ARG "ONE_PROCESS" "" "SOURCES;LIBS;LABELS;LONG" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  fracture_set_warnings(${name})
  if(ARG_ONE_PROCESS)
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABELS}")
  else()
    # gtest_discover_tests passes PROPERTIES through a POST_BUILD command line, where a list
    # loses its separators (LABELS "pipeline;slow" became LABELS pipeline, slow a stray word:
    # test_grain_crush_scene's "slow" never reached ctest). So the labels are
    # joined into one, "pipeline-slow": ctest -L / -LE take regular expressions, and both
    # -L pipeline and -LE slow select it.
    list(JOIN ARG_LABELS "-" label)
    if(ARG_LONG)
      list(JOIN ARG_LONG ":" long)
      gtest_discover_tests(${name} TEST_FILTER "-${long}" TEST_LIST ${name}_QUICK
                           PROPERTIES LABELS "${label}" DISCOVERY_TIMEOUT 60)
      gtest_discover_tests(${name} TEST_FILTER "${long}" TEST_LIST ${name}_LONG
                           PROPERTIES LABELS "${label}-long" DISCOVERY_TIMEOUT 60)
    else()
      gtest_discover_tests(${name} PROPERTIES LABELS "${label}" DISCOVERY_TIMEOUT 60)
    endif()
  endif()
endfunction()

add_subdirectory(solver)
add_subdirectory(mesher)
add_subdirectory(output)
add_subdirectory(pipeline)

# solver/'s parts include only their own part or lower ones, and no file includes itself
# (docs/architecture.md, "Inside solver/").
add_test(NAME solver.layers
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/check-solver-layers.py)
set_tests_properties(solver.layers PROPERTIES LABELS solver)

# No library file over 600 lines, no function over about 80 (tools/check-code-size.py; limit 90
# lines), and the check itself on trees made to break each rule.
add_test(NAME tools.code_size
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/check-code-size.py)
add_test(NAME tools.check_code_size
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/tools/test_check_code_size.py)
set_tests_properties(tools.code_size tools.check_code_size PROPERTIES LABELS tools)

# Reference docs apart from the notebook (tools/check-docs.py): no date of work or diary heading
# outside docs/notebook/, every docs/*.md under 400 lines, no figure marked stale, every path and
# section a doc names there; and the check itself on trees made to break each rule.
add_test(NAME docs.reference
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/check-docs.py)
add_test(NAME docs.check_docs
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/tools/test_check_docs.py)
set_tests_properties(docs.reference docs.check_docs PROPERTIES LABELS docs)

# The workflow's run script (workflow/scripts/run_fracture.py), with a stand-in fracture command.
add_test(NAME workflow.run_fracture
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/workflow/test_run_fracture.py)
set_tests_properties(workflow.run_fracture PROPERTIES LABELS "workflow;long")
# The long ensembles' completed members kept in the repository (workflow/scripts/kept_results.py),
# with the real fracture ensemble: kept, restored, taken as done, refused under other settings.
add_test(NAME workflow.kept_results
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/workflow/test_kept_results.py
                 $<TARGET_FILE:fracture>)
set_tests_properties(workflow.kept_results PROPERTIES LABELS "workflow;long")

# The creep study's delayed-failure detection and fit window, on synthetic runs.
add_test(NAME studies.oedometer_creep
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/studies/test_oedometer_creep.py)
set_tests_properties(studies.oedometer_creep PROPERTIES LABELS "studies;long")

# Every study reads runs through python/fracture and writes tables with its markdown_table.
add_test(NAME studies.one_reader
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/studies/test_one_reader.py)
set_tests_properties(studies.one_reader PROPERTIES LABELS studies)

# Fig. 2's chart and its statement tests, on synthetic runs with known effects.
add_test(NAME studies.fig2_chart
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/studies/test_fig2_chart.py)
set_tests_properties(studies.fig2_chart PROPERTIES LABELS "studies;long")

# The post-processing package python/fracture (readers, the ensemble comparison, plots), on
# synthetic runs and ensembles written by the tests themselves.
add_test(NAME python_package
         COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/python/tests
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/python)
set_tests_properties(python_package PROPERTIES LABELS "python;long")
# The workflow through a real one-node Slurm (tools/local-slurm.sh start first; .ci/run does):
# skipped (77) when no cluster answers, and only run with `ctest -L cluster`.
add_test(NAME cluster.local_slurm COMMAND bash ${PROJECT_SOURCE_DIR}/tests/cluster/test_local_slurm.sh)
set_tests_properties(cluster.local_slurm PROPERTIES LABELS "cluster;long" SKIP_RETURN_CODE 77 TIMEOUT 600)

# tools/repin-hashes.py (re-pins the fixed-seed hashes after a deliberate change of results),
# on a GoogleTest log of the real format in a scratch source tree.
add_test(NAME tools.repin_hashes
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/tools/test_repin_hashes.py)
set_tests_properties(tools.repin_hashes PROPERTIES LABELS tools)

# Every LONG pattern of fracture_add_test names a test of its executable (a pattern that matches
# nothing would leave a long test in the quick suite without a word).
add_test(NAME tools.long_labels
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/tools/test_long_labels.py)
set_tests_properties(tools.long_labels PROPERTIES LABELS tools)
