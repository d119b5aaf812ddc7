# tests for pipeline/
fracture_add_test(test_scene_config SOURCES test_scene_config.cpp LIBS fracture_pipeline LABELS pipeline)
fracture_add_test(test_interface_scene SOURCES test_interface_scene.cpp LIBS fracture_pipeline LABELS pipeline
                  LONG InterfaceScene.TwelveFigureOneCurvesMatchTheCorrectedEquationSix
                       InterfaceScene.FragmentParticleAndLawMethodsAgree
                       InterfaceScene.HeldLoadCreepsToTheClosedFormRuptureTime
                       InterfaceScene.ShearIsTensionOfTheEffectiveStress
                       InterfaceScene.CommandLineRefusesBadInputWithAClearMessage)
target_compile_definitions(test_interface_scene PRIVATE FRACTURE_EXE="$<TARGET_FILE:fracture>")
target_include_directories(test_interface_scene PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/src)
add_dependencies(test_interface_scene fracture)
fracture_add_test(test_sample_preparation SOURCES test_sample_preparation.cpp LIBS fracture_pipeline LABELS pipeline)
fracture_add_test(test_run_control SOURCES test_run_control.cpp LIBS fracture_pipeline LABELS pipeline)
fracture_add_test(test_grain_crush_scene SOURCES test_grain_crush_scene.cpp LIBS fracture_pipeline LABELS "pipeline;slow")
# One process: the OedometerRun tests share one run (SetUpTestSuite).
fracture_add_test(test_oedometer SOURCES test_oedometer.cpp LIBS fracture_pipeline VTK::CommonCore VTK::CommonDataModel VTK::IOXML LABELS "pipeline;long" ONE_PROCESS)
target_compile_definitions(test_oedometer PRIVATE FRACTURE_EXE="$<TARGET_FILE:fracture>")
# Tests of pipeline-internal pieces (pipeline/src/*.hpp: no public header holds them).
target_include_directories(test_oedometer PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/src)
add_dependencies(test_oedometer fracture)
# `fracture mesh` and `fracture shapes generate` end to end (runs the fracture executable).
fracture_add_test(test_mesh_command SOURCES test_mesh_command.cpp
                  LIBS fracture_mesher fracture_pipeline nlohmann_json::nlohmann_json VTK::CommonCore
                       VTK::CommonDataModel VTK::IOXML
                  LABELS pipeline)
add_dependencies(test_mesh_command fracture)
target_include_directories(test_mesh_command PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/src)
target_compile_definitions(test_mesh_command PRIVATE FRACTURE_EXE="$<TARGET_FILE:fracture>"
                                                     FRACTURE_SHAPES_DIR="${PROJECT_SOURCE_DIR}/shapes")
fracture_add_test(test_scene_keys SOURCES test_scene_keys.cpp LIBS fracture_pipeline LABELS pipeline
                  LONG SharedKeys.EveryKindThatSimulatesBodiesWritesFramesUnderTheSameKeys)
fracture_add_test(test_child_process SOURCES test_child_process.cpp LIBS fracture_pipeline LABELS pipeline)
target_include_directories(test_child_process PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/src)
# `fracture run` end to end: run directory lock, --force, --resume cleanup, exit statuses.
fracture_add_test(test_run_command SOURCES test_run_command.cpp LIBS fracture_pipeline LABELS pipeline
                  LONG RunCommand.SecondRunIntoARunDirectoryIsRefusedUnlessForced
                       RunCommand.CheckReadsEveryShippedSceneAndWritesNothing
                       RunCommand.BadSceneLeavesAnEarlierRunIntact)
target_compile_definitions(test_run_command PRIVATE FRACTURE_EXE="$<TARGET_FILE:fracture>")
add_dependencies(test_run_command fracture)
target_include_directories(test_run_command PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/src)
fracture_add_test(test_oedometer_sample SOURCES test_oedometer_sample.cpp LIBS fracture_pipeline LABELS pipeline)
# The oedometer loading's escape check (pipeline/src/platen_loading.hpp) on crafted states.
fracture_add_test(test_box_escape SOURCES test_box_escape.cpp LIBS fracture_pipeline LABELS pipeline
                  LONG BoxEscape.ANewtonRunThatThrowsAParticleOutStopsWithStatusOneNamingIt)
target_include_directories(test_box_escape PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/src)
# Newton's unique contact impulses at scene level: the coarse grain crush over 5 orderings.
fracture_add_test(test_uniqueness_scene SOURCES test_uniqueness_scene.cpp LIBS fracture_pipeline fracture_mesher LABELS pipeline)
target_include_directories(test_uniqueness_scene PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/src)
target_compile_definitions(test_box_escape PRIVATE FRACTURE_EXE="$<TARGET_FILE:fracture>")
add_dependencies(test_box_escape fracture)
# Twins: the small oedometer scene, stress rates 1e-9 apart, newton, 4 s (two runs of ~30 s).
# (ONE_PROCESS: add_test keeps both labels; gtest_discover_tests drops all but the first, so the
# "slow" of test_grain_crush_scene above does not reach ctest -L slow.)
fracture_add_test(test_twins_scene SOURCES test_twins_scene.cpp LIBS fracture_pipeline LABELS "pipeline;slow" ONE_PROCESS)
# The event-driven hold where it must not help (tiny samples, seconds each).
fracture_add_test(test_event_jump_scene SOURCES test_event_jump_scene.cpp LIBS fracture_pipeline VTK::CommonCore VTK::CommonDataModel VTK::IOXML LABELS pipeline
                  LONG EventJumpScene.ASampleThatNeverComesToRestNeverJumpsAndIsTheSteppedRun)
# The event-driven hold against stepping on the 12-grain scene (about 30 s).
fracture_add_test(test_event_jump_hold SOURCES test_event_jump_hold.cpp LIBS fracture_pipeline LABELS "pipeline;slow")
# `fracture ensemble` end to end (runs the fracture executable; about 20 s).
fracture_add_test(test_ensemble_command SOURCES test_ensemble_command.cpp LIBS fracture_pipeline nlohmann_json::nlohmann_json LABELS pipeline
                  LONG EnsembleCommand.AStoppedEnsembleResumesToTheSameBitsAsAnUninterruptedOne
                       EnsembleCommand.OtherSettingsIntoTheSameDirectoryAreRefusedAndForceClearsThem)
target_compile_definitions(test_ensemble_command PRIVATE FRACTURE_EXE="$<TARGET_FILE:fracture>")
target_include_directories(test_ensemble_command PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/src)
add_dependencies(test_ensemble_command fracture)
# Inputs that are not regular files (FIFOs, devices) refused at once (runs the executable).
fracture_add_test(test_run_inputs SOURCES test_run_inputs.cpp LIBS fracture_pipeline LABELS pipeline)
target_compile_definitions(test_run_inputs PRIVATE FRACTURE_EXE="$<TARGET_FILE:fracture>")
add_dependencies(test_run_inputs fracture)
target_include_directories(test_run_inputs PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/src)
# Run directories end to end: --force, foreign files, mesh and shapes outputs, links (runs the
# executable).
fracture_add_test(test_run_directory SOURCES test_run_directory.cpp LIBS fracture_pipeline LABELS pipeline
                  LONG RunDirectory.ForceClearsTheEarlierRunOnceTheNewRunIsRecorded
                       RunDirectory.ForceKeepsTheEarlierRunWhen*
                       RunDirectory.ADirectoryHoldingFilesFractureDidNotWriteIsRefusedNamingThem
                       RunDirectory.APlanted*)
target_compile_definitions(test_run_directory PRIVATE FRACTURE_EXE="$<TARGET_FILE:fracture>")
add_dependencies(test_run_directory fracture)
target_include_directories(test_run_directory PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/src)
# Physically absurd oedometer settings refused naming the key (runs the executable).
fracture_add_test(test_physical_bounds SOURCES test_physical_bounds.cpp LIBS fracture_pipeline LABELS pipeline)
target_compile_definitions(test_physical_bounds PRIVATE FRACTURE_EXE="$<TARGET_FILE:fracture>")
add_dependencies(test_physical_bounds fracture)
target_include_directories(test_physical_bounds PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/src)
# Fragment ids stable in time (pipeline/src/scene_common.cpp) on hand-made glue.
fracture_add_test(test_fragment_ids SOURCES test_fragment_ids.cpp LIBS fracture_pipeline LABELS pipeline)
target_include_directories(test_fragment_ids PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/src)
# Messages a user meets: did you mean, one pass, sizes, usage and version, the end of a run.
fracture_add_test(test_messages SOURCES test_messages.cpp LIBS fracture_pipeline LABELS pipeline)
target_compile_definitions(test_messages PRIVATE FRACTURE_EXE="$<TARGET_FILE:fracture>")
target_include_directories(test_messages PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/src)
add_dependencies(test_messages fracture)
# The key tables against the readers (pipeline/src/key_table.hpp): every key read is listed, every
# entry read, defaults used and accepted, ranges refused outside, renamed and removed keys.
fracture_add_test(test_keys SOURCES test_keys.cpp LIBS fracture_pipeline LABELS pipeline)
target_include_directories(test_keys PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/src)
# The docs' key tables are `fracture keys --markdown` (and the command itself, run).
fracture_add_test(test_keys_docs SOURCES test_keys_docs.cpp LIBS fracture_pipeline LABELS pipeline)
target_include_directories(test_keys_docs PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/src)
target_compile_definitions(test_keys_docs PRIVATE FRACTURE_EXE="$<TARGET_FILE:fracture>")
add_dependencies(test_keys_docs fracture)
# pictures/*.json: no non-finite number (pipeline/src/oedometer_frames.cpp, write_picture).
fracture_add_test(test_picture_files SOURCES test_picture_files.cpp LIBS fracture_pipeline LABELS pipeline)
target_include_directories(test_picture_files PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/src)
# The VTK frames a resume lists again: checked against checkpoint.json's records, a damaged one
# refused by name or written again by --replay (tiny oedometer runs, about 20 s).
fracture_add_test(test_resume_frames SOURCES test_resume_frames.cpp LIBS fracture_pipeline LABELS "pipeline;long" ONE_PROCESS)
target_include_directories(test_resume_frames PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/src)
# Non-convex grains crushed in both worlds: the pieces of a particle never part.
fracture_add_test(test_nonconvex_crush SOURCES test_nonconvex_crush.cpp
                  LIBS fracture_pipeline fracture_mesher nlohmann_json::nlohmann_json
                  LABELS "pipeline;slow")
target_include_directories(test_nonconvex_crush PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/src)
# grains.extend and box.reference_grains: samples larger than a shape file (docs/scaling.md).
fracture_add_test(test_grain_source SOURCES test_grain_source.cpp LIBS fracture_pipeline fracture_mesher LABELS pipeline)
target_include_directories(test_grain_source PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/src)
# The deposit's speed paths against the deposit without them (docs/scaling.md).
fracture_add_test(test_deposit_twins SOURCES test_deposit_twins.cpp LIBS fracture_pipeline LABELS "pipeline;long")
# The hand-drawn non-convex grains in the small oedometer: deposit, loading, outputs by particle.
fracture_add_test(test_nonconvex_oedometer SOURCES test_nonconvex_oedometer.cpp
                  LIBS fracture_pipeline nlohmann_json::nlohmann_json LABELS "pipeline;slow")
# Where overlaps come from (pipeline/src/overlap_origins.hpp): hand-made contact lists and a run.
fracture_add_test(test_overlap_origins SOURCES test_overlap_origins.cpp LIBS fracture_pipeline LABELS pipeline)
target_include_directories(test_overlap_origins PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/src)
