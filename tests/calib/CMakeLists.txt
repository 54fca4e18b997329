# Fake solver with dem-run's CLI for the dem-sweep tests (the real one lives in solver/).
add_executable(fake-dem-run fake_dem_run.cpp)
target_link_libraries(fake-dem-run PRIVATE hdf5::hdf5)

add_executable(calib_tests iso_test.cpp plot_golden_test.cpp ced_bounds_test.cpp sweep_test.cpp bounds_sweep_test.cpp)
target_link_libraries(calib_tests PRIVATE dd_calib dd_test_main hdf5::hdf5)
target_compile_definitions(calib_tests PRIVATE
  FAKE_DEM_RUN="$<TARGET_FILE:fake-dem-run>" DEM_SWEEP="$<TARGET_FILE:dem-sweep>" DEM_ANGLES="$<TARGET_FILE:dem-angles>")
add_dependencies(calib_tests fake-dem-run dem-sweep dem-angles)
catch_discover_tests(calib_tests)
