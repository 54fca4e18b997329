# dd_calib: sweep planning/running/collecting (dem-sweep) and iso-band calibration analysis (dem-iso).
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
if(NOT TARGET CLI11::CLI11 OR NOT TARGET tomlplusplus::tomlplusplus)
  message(FATAL_ERROR "calib needs CLI11 (libcli11-dev) and toml++ (libtomlplusplus-dev)")
endif()

add_library(dd_calib STATIC
  csv.cpp results_table.cpp measurements.cpp surface.cpp raster.cpp iso.cpp report.cpp
  contour.cpp plot_canvas.cpp plot.cpp ced_bounds.cpp
  sampling.cpp design.cpp manifest.cpp runner.cpp collect.cpp angles_bridge.cpp slurm.cpp bounds_sweep.cpp results_h5.cpp
  diagnose.cpp diagnose_config.cpp diagnose_report.cpp diagnose_synth.cpp)
target_include_directories(dd_calib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dd_calib
  PUBLIC Eigen3::Eigen
  PUBLIC PkgConfig::CAIRO
  PRIVATE dd_postproc tomlplusplus::tomlplusplus hdf5::hdf5)  # postproc: angles of the run files

add_executable(dem-iso apps/dem_iso.cpp)
target_link_libraries(dem-iso PRIVATE dd_calib CLI11::CLI11)

add_executable(dem-sweep apps/dem_sweep.cpp)
target_link_libraries(dem-sweep PRIVATE dd_calib CLI11::CLI11)
# Next to dem-run, so the default solver of dem-sweep ("dem-run" beside it) is found in a build tree.
add_executable(dem-diagnose apps/dem_diagnose.cpp)
target_link_libraries(dem-diagnose PRIVATE dd_calib CLI11::CLI11)
set_target_properties(dem-iso dem-sweep dem-diagnose PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
# dem-calibrate and its library dd_calibrate (emulators, history matching): calib/calibrate/.
add_subdirectory(calibrate)
