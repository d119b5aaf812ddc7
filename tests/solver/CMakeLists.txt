fracture_add_test(test_interface_law SOURCES test_interface_law.cpp LIBS fracture_solver LABELS solver)
fracture_add_test(test_body SOURCES test_body.cpp LIBS fracture_solver LABELS solver)
fracture_add_test(test_broad_phase SOURCES test_broad_phase.cpp LIBS fracture_solver LABELS solver)
fracture_add_test(test_manifold SOURCES test_manifold.cpp LIBS fracture_solver LABELS solver)
