# Benchmarks: one program per module, run by hand (docs/benchmarks.md), never by ctest.
function(fracture_add_bench name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} benchmark::benchmark)
  fracture_set_warnings(${name})
endfunction()

fracture_add_bench(bench_interface_law SOURCES bench_interface_law.cpp LIBS fracture_solver)
fracture_add_bench(bench_mesher SOURCES bench_mesher.cpp LIBS fracture_mesher)
fracture_add_bench(bench_solver SOURCES bench_solver.cpp LIBS fracture_solver)
# study driver for studies/solver_cluster_rigidity.py (not a benchmark; built alongside them)
fracture_add_bench(solver_cluster_study SOURCES ${PROJECT_SOURCE_DIR}/studies/solver_cluster_study.cpp LIBS fracture_solver)
fracture_add_bench(bench_fragment SOURCES bench_fragment.cpp LIBS fracture_pipeline)
