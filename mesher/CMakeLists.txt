# mesher/: grain outlines to glued-particle assemblies (CGAL inside, plain types outside).
add_library(fracture_mesher INTERFACE)
target_include_directories(fracture_mesher INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
