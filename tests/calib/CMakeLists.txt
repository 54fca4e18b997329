# Fake solver with dem-run's CLI for the dem-sweep tests (the real one lives in solver/).
add_executable(fake-dem-run fake_dem_run.cpp)
target_link_libraries(fake-dem-run PRIVATE hdf5::hdf5)

# diagnose_fake_test.cpp: the discrepancy loop through the dem-sweep and dem-diagnose CLIs on the fake solver
# (tag [diagnose][fake], about a minute on 2 cores).
add_executable(calib_tests iso_test.cpp plot_golden_test.cpp ced_bounds_test.cpp sweep_test.cpp bounds_sweep_test.cpp
  diagnose_test.cpp diagnose_fake_test.cpp reliability_test.cpp)
target_link_libraries(calib_tests PRIVATE dd_calib dd_test_main hdf5::hdf5)
target_compile_definitions(calib_tests PRIVATE
  FAKE_DEM_RUN="$<TARGET_FILE:fake-dem-run>" DEM_SWEEP="$<TARGET_FILE:dem-sweep>" DEM_ANGLES="$<TARGET_FILE:dem-angles>"
  DEM_DIAGNOSE="$<TARGET_FILE:dem-diagnose>")
add_dependencies(calib_tests fake-dem-run dem-sweep dem-angles dem-diagnose)
catch_discover_tests(calib_tests EXTRA_ARGS --warn NoTests)

# End-to-end sweep with the real dem-run and the real angles (tag [e2e], label e2e; about a minute on 2 cores).
add_executable(calib_e2e_tests e2e_sweep_test.cpp)
target_link_libraries(calib_e2e_tests PRIVATE dd_calib dd_test_main hdf5::hdf5)
target_compile_definitions(calib_e2e_tests PRIVATE DEM_RUN="$<TARGET_FILE:dem-run>")
add_dependencies(calib_e2e_tests dem-run)
catch_discover_tests(calib_e2e_tests EXTRA_ARGS --warn NoTests PROPERTIES LABELS "e2e" TIMEOUT 600)

# Real single-node SLURM (exit 77 = skipped when slurm-wlm/munge are not installed or not root).
add_test(NAME calib_slurm_e2e
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_e2e.sh $<TARGET_FILE:dem-sweep> $<TARGET_FILE:fake-dem-run>
          ${CMAKE_CURRENT_BINARY_DIR}/slurm_e2e $<TARGET_FILE:dem-run> ${PROJECT_SOURCE_DIR}/data/cases)
set_tests_properties(calib_slurm_e2e PROPERTIES SKIP_RETURN_CODE 77 LABELS "slurm" TIMEOUT 300)

# dem-calibrate (calib/calibrate/): GP closed forms, LOO, history matching on analytic toys, the calibration file,
# and the plan/run/status/report loop on the fake solver with resume after a crash and a kill (tag [calibrate]).
add_executable(calibrate_tests calibrate_test.cpp calibrate_loop_test.cpp)
target_link_libraries(calibrate_tests PRIVATE dd_calibrate dd_test_main)
target_compile_definitions(calibrate_tests PRIVATE
  FAKE_DEM_RUN="$<TARGET_FILE:fake-dem-run>" DEM_CALIBRATE="$<TARGET_FILE:dem-calibrate>")
add_dependencies(calibrate_tests fake-dem-run dem-calibrate)
catch_discover_tests(calibrate_tests EXTRA_ARGS --warn NoTests)
