# output/: atomic files, CSV series, JSON summaries, VTK writers (ParaView), chart scripts.
add_library(fracture_output
  src/atomic_file.cpp
  src/csv_series.cpp
)
target_include_directories(fracture_output PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fracture_output PUBLIC nlohmann_json::nlohmann_json)
fracture_set_warnings(fracture_output)
