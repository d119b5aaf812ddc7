# solver/: the damaging interface law and the NSCD solvers. Pure computation, no I/O.
# Its parts, each a folder of src/ with its headers in the same folder of include/fracture/solver/,
# from the ground up (a part includes only the parts before it; vec2.hpp and state_archive.hpp
# are below them all):
#   law/     the damaging interface law, glued interfaces and their damage update
#   bodies/  rigid convex polygons, contact manifolds, the broad phase
#   contact/ the contact problem of a step, its solvers (NLGS, Newton) and the residual
#   worlds/  the particle and fragment steppers: step options, the step, fragment forces and
#            topology, event jumps
add_library(fracture_solver
  src/law/interface_law.cpp
  src/law/interface.cpp
  src/bodies/body.cpp
  src/bodies/broad_phase.cpp
  src/bodies/manifold.cpp
  src/bodies/reference_pile.cpp
  src/contact/constraint_row.cpp
  src/contact/contact_solver.cpp
  src/contact/contact_residual.cpp
  src/contact/local_problem.cpp
  src/contact/newton_stage1.cpp
  src/contact/newton_selection.cpp
  src/contact/newton_pattern.cpp
  src/contact/newton_contact.cpp
  src/contact/contact_problem.cpp
  src/contact/overlap_projection.cpp
  src/worlds/step_profile.cpp
  src/worlds/checks.cpp
  src/worlds/world_options.cpp
  src/worlds/step_core.cpp
  src/worlds/step_common.cpp
  src/worlds/particle_world.cpp
  src/worlds/topology.cpp
  src/worlds/bounded_qp.cpp
  src/worlds/fragment_force_assembly.cpp
  src/worlds/fragment_force_deflation.cpp
  src/worlds/fragment_forces.cpp
  src/worlds/fragment_world.cpp
  src/worlds/fragment_world_topology.cpp
  src/worlds/fragment_world_split.cpp
  src/worlds/fragment_world_forces.cpp
  src/worlds/fragment_world_state.cpp
  src/worlds/worker_pool.cpp
  src/worlds/event_jump.cpp
)
target_include_directories(fracture_solver PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_package(Threads REQUIRED)
target_link_libraries(fracture_solver PUBLIC fracture_geometry Eigen3::Eigen PRIVATE box2d::box2d
                      Threads::Threads)
fracture_set_warnings(fracture_solver)
# The partitioned NLGS order runs on OpenMP threads; without OpenMP it runs serially (same
# results). The fragment force stage has its own sleeping worker pool (src/worlds/worker_pool.hpp).
if(OpenMP_CXX_FOUND)
  target_link_libraries(fracture_solver PRIVATE OpenMP::OpenMP_CXX)
endif()
