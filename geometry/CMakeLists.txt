# geometry/: the one 2D point type (fracture::Vec2) shared by mesher, solver and output.
# Header-only, no dependencies, so every module can use it without depending on the others.
add_library(fracture_geometry INTERFACE)
target_include_directories(fracture_geometry INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
