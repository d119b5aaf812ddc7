# tests for pipeline/
fracture_add_test(test_scene_config SOURCES test_scene_config.cpp LIBS fracture_pipeline LABELS pipeline)
fracture_add_test(test_interface_scene SOURCES test_interface_scene.cpp LIBS fracture_pipeline LABELS pipeline)
target_compile_definitions(test_interface_scene PRIVATE FRACTURE_EXE="$<TARGET_FILE:fracture>")
add_dependencies(test_interface_scene fracture)
fracture_add_test(test_sample_preparation SOURCES test_sample_preparation.cpp LIBS fracture_pipeline LABELS pipeline)
fracture_add_test(test_run_control SOURCES test_run_control.cpp LIBS fracture_pipeline LABELS pipeline)
fracture_add_test(test_grain_crush_scene SOURCES test_grain_crush_scene.cpp LIBS fracture_pipeline LABELS "pipeline;slow")
