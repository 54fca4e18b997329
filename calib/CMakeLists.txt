# dd_calib: sweep planning/running/collecting (dem-sweep) and iso-band calibration analysis (dem-iso).
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
if(NOT TARGET CLI11::CLI11 OR NOT TARGET tomlplusplus::tomlplusplus)
  message(FATAL_ERROR "calib needs CLI11 (libcli11-dev) and toml++ (libtomlplusplus-dev)")
endif()

# The GP emulator of dem-calibrate (calib/calibrate/gp.cpp) on its own, for dem-diagnose's GP base surrogate too.
# NLopt (libnlopt-cxx-dev) maximises the GP marginal likelihood.
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt)
add_library(dd_gp STATIC calibrate/gp.cpp)
# Serial Eigen: a resumed calibration re-derives its emulators and must get the same bits whatever OMP_NUM_THREADS.
target_compile_definitions(dd_gp PRIVATE EIGEN_DONT_PARALLELIZE)
target_include_directories(dd_gp PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dd_gp PUBLIC Eigen3::Eigen PRIVATE PkgConfig::NLOPT)

# One folder per stage, in data-flow order (docs/architecture.md): the results table and the experiment, sweeps
# of dem-run, response surfaces and bands, plots and reports, the discrepancy loop.
add_library(dd_calib STATIC
  table/csv.cpp table/results_table.cpp table/results_h5.cpp table/measurements.cpp table/angles_bridge.cpp
  table/toml_file.cpp
  sweep/sampling.cpp sweep/design.cpp sweep/manifest.cpp sweep/runner.cpp sweep/collect.cpp sweep/slurm.cpp
  sweep/ced_bounds.cpp sweep/bounds_sweep.cpp
  surface/surface.cpp surface/raster.cpp surface/contour.cpp surface/iso.cpp
  plot/plot_canvas.cpp plot/plot.cpp plot/report.cpp
  diagnose/diagnose.cpp diagnose/base_surrogate.cpp diagnose/diagnose_config.cpp diagnose/diagnose_report.cpp
  diagnose/diagnose_synth.cpp)
# Includes name the path from the repository root: "calib/sweep/design.hpp".
target_include_directories(dd_calib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dd_calib
  PUBLIC Eigen3::Eigen dd_gp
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
