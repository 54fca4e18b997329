add_executable(dd_postproc_tests
  line_fit_test.cpp
  particle_angles_test.cpp
  liggghts_dump_test.cpp
  run_file_test.cpp
  photo_angles_test.cpp
  calibration_test.cpp
  bad_input_test.cpp
  drum_test.cpp
  render_snapshot_test.cpp
  batch_test.cpp
  cli_test.cpp
  frame_offset_test.cpp
  reliability_test.cpp
  test_helpers.cpp
)
target_link_libraries(dd_postproc_tests PRIVATE dd_postproc dd_test_main)
target_compile_definitions(dd_postproc_tests PRIVATE DEM_ANGLES_EXE="$<TARGET_FILE:dem-angles>")
add_dependencies(dd_postproc_tests dem-angles)
catch_discover_tests(dd_postproc_tests EXTRA_ARGS --warn NoTests)
