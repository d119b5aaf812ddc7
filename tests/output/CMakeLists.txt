# tests for output/
fracture_add_test(test_csv_series SOURCES test_csv_series.cpp LIBS fracture_output LABELS output)
fracture_add_test(test_vtk_writer SOURCES test_vtk_writer.cpp
                  LIBS fracture_output VTK::CommonCore VTK::CommonDataModel VTK::IOXML LABELS output)
fracture_add_test(test_assembly_frames SOURCES test_assembly_frames.cpp
                  LIBS fracture_output VTK::CommonCore VTK::CommonDataModel VTK::IOXML LABELS output)
fracture_add_test(test_fclib_file SOURCES test_fclib_file.cpp LIBS fracture_output FCLIB::fclib LABELS output)
fracture_add_test(test_atomic_file SOURCES test_atomic_file.cpp LIBS fracture_output LABELS output)
fracture_add_test(test_fclib_rows SOURCES test_fclib_rows.cpp LIBS fracture_pipeline LABELS output
                  LONG FclibRows.ContactSolveRefusesEachHostileFileByName)
target_include_directories(test_fclib_rows PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_include_directories(test_fclib_rows PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/src)
target_compile_definitions(test_fclib_rows PRIVATE FRACTURE_EXE="$<TARGET_FILE:fracture>")
add_dependencies(test_fclib_rows fracture)
fracture_add_test(test_fclib_hostile SOURCES test_fclib_hostile.cpp LIBS fracture_output LABELS output)
# The ParaView view of a run (output/paraview/open_run.py, tools/paraview-screenshot.sh): the last
# frame of a tiny crush rendered headless, many colours for many fragments. Skipped (77) only when
# ParaView or Xvfb is absent (tools/install-paraview.sh; .ci/run installs them).
add_test(NAME output.paraview_render
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/output/test_paraview_render.py
                 $<TARGET_FILE:fracture>)
set_tests_properties(output.paraview_render PROPERTIES LABELS "output;slow" SKIP_RETURN_CODE 77 TIMEOUT 300)
