# pipeline/: scenes (TOML) from shape files to results; the only module that knows both the
# mesher and the solver. Builds the `fracture` executable.
add_library(fracture_pipeline
  src/scene_config.cpp
  src/scene_config_keys.cpp
  src/key_table.cpp
  src/key_specs_shared.cpp
  src/key_specs_kinds.cpp
  src/keys_command.cpp
  src/interface_scene.cpp
  src/pile_scene.cpp
  src/grain_crush_scene.cpp
  src/oedometer_scene.cpp
  src/oedometer_config.cpp
  src/oedometer_deposit.cpp
  src/oedometer_loading.cpp
  src/oedometer_loading_outputs.cpp
  src/oedometer_loading_state.cpp
  src/overlap_origins.cpp
  src/oedometer_frames.cpp
  src/oedometer_checkpoint.cpp
  src/build_identity.cpp
  src/run_cost.cpp
  src/oedometer_sample.cpp
  src/run_command.cpp
  src/ensemble_command.cpp
  src/ensemble_member.cpp
  src/mesh_command.cpp
  src/shapes_command.cpp
  src/run_control.cpp
  src/sample_preparation.cpp
  src/scene_common.cpp
  src/scene_keys.cpp
  src/grain_source.cpp
  src/glued_particles.cpp
  src/platen_loading.cpp
  src/child_process.cpp
  src/contact_problem_file.cpp
  src/contact_solve_command.cpp
)
target_include_directories(fracture_pipeline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fracture_pipeline
  PUBLIC fracture_solver fracture_mesher fracture_output tomlplusplus::tomlplusplus
         nlohmann_json::nlohmann_json CLI11::CLI11)
fracture_set_warnings(fracture_pipeline)
target_compile_definitions(fracture_pipeline PUBLIC
  FRACTURE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(fracture src/main.cpp)
target_link_libraries(fracture PRIVATE fracture_pipeline)
fracture_set_warnings(fracture)
