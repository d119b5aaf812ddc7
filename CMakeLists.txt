# fracture: rigid particles glued by damaging interfaces, solved by non-smooth contact dynamics.
# Data flows shapes/ -> mesher/ -> pipeline/ -> solver/ -> output/; see docs/architecture.md.
cmake_minimum_required(VERSION 3.25)
# C is enabled only for FindHDF5 (pulled in by FCLib), which test-compiles a C file.
project(fracture VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FRACTURE_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
option(FRACTURE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FRACTURE_BUILD_TESTS "Build the GoogleTest suite" ON)
option(FRACTURE_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(FRACTURE_FUZZ "Build the libFuzzer targets of fuzz/ (clang only; tools/run-fuzzers.sh)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(FractureWarnings)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(box2d REQUIRED)
find_package(CGAL REQUIRED)
find_package(VTK REQUIRED COMPONENTS CommonCore CommonDataModel IOXML)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(OpenMP COMPONENTS CXX)
find_package(fclib 3.1 REQUIRED CONFIG)
# fclib-config.cmake clears CMAKE_CXX_STANDARD: set it again.
set(CMAKE_CXX_STANDARD 20)

if(FRACTURE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "FRACTURE_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # Every library is instrumented for libFuzzer's coverage and checked by ASan and UBSan; only
  # the fuzz targets link libFuzzer's main (fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(geometry)
add_subdirectory(solver)
add_subdirectory(mesher)
add_subdirectory(output)
add_subdirectory(pipeline)

if(FRACTURE_FUZZ)
  add_subdirectory(fuzz)
endif()
if(FRACTURE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(FRACTURE_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
