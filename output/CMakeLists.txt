# output/: atomic files, CSV series, JSON summaries, VTK writers (ParaView), chart scripts.
add_library(fracture_output
  src/atomic_file.cpp
  src/csv_series.cpp
  src/vtk_polydata.cpp
  src/vtk_collection.cpp
  src/assembly_frames.cpp
)
target_include_directories(fracture_output PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fracture_output PUBLIC nlohmann_json::nlohmann_json)
# VTK stays PRIVATE: the vtk_*.hpp headers trade plain types only.
target_link_libraries(fracture_output PRIVATE VTK::CommonCore VTK::CommonDataModel VTK::IOXML)
fracture_set_warnings(fracture_output)

# FCLib export of one step's contact problem (libfclib-dev; optional: built only when found).
# Its package config looks for HDF5's C component (so C must be enabled) and clears
# CMAKE_CXX_STANDARD in the calling scope: find it inside a function, which scopes variables;
# GLOBAL makes FCLIB::fclib visible to the tests.
function(fracture_find_fclib)
  find_package(fclib CONFIG QUIET GLOBAL)
  set(fclib_FOUND ${fclib_FOUND} PARENT_SCOPE)
endfunction()
include(CheckLanguage)
check_language(C)
if(CMAKE_C_COMPILER)
  enable_language(C)
  fracture_find_fclib()
endif()
if(fclib_FOUND)
  add_library(fracture_fclib src/fclib_export.cpp)
  target_include_directories(fracture_fclib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(fracture_fclib PUBLIC fracture_solver PRIVATE FCLIB::fclib)
  message(STATUS "FCLib found: building fracture_fclib (output/fclib_export.hpp)")
  fracture_set_warnings(fracture_fclib)
endif()
