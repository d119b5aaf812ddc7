# solver/: the damaging interface law and the NSCD solvers. Pure computation, no I/O.
add_library(fracture_solver
  src/interface_law.cpp
  src/body.cpp
  src/broad_phase.cpp
  src/manifold.cpp
  src/contact_solver.cpp
  src/contact_problem.cpp
  src/local_problem.cpp
  src/event_jump.cpp
  src/step_profile.cpp
  src/topology.cpp
  src/contact_residual.cpp
  src/newton_contact.cpp
  src/interface.cpp
  src/nscd.cpp
  src/reference_pile.cpp
  src/fragment_forces.cpp
  src/fragment_world.cpp
  src/step_common.cpp
  src/worker_pool.cpp
)
target_include_directories(fracture_solver PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_package(Threads REQUIRED)
target_link_libraries(fracture_solver PUBLIC fracture_geometry Eigen3::Eigen PRIVATE box2d::box2d
                      Threads::Threads)
fracture_set_warnings(fracture_solver)
# The partitioned NLGS order runs on OpenMP threads; without OpenMP it runs serially (same
# results). The fragment force stage has its own sleeping worker pool (src/worker_pool.hpp).
if(OpenMP_CXX_FOUND)
  target_link_libraries(fracture_solver PRIVATE OpenMP::OpenMP_CXX)
endif()
