# dd_calibrate: emulators, history matching and the dem-calibrate loop over dem-sweep folders (docs/calibrate.md).
# NLopt (libnlopt-cxx-dev, found in calib/CMakeLists.txt) maximises the GP marginal likelihood (dd_gp, gp.cpp) and
# refines the best point.
add_library(dd_calibrate STATIC
  config.cpp history.cpp posterior.cpp calibration.cpp calib_report.cpp calib_plots.cpp)
# Serial Eigen: a resumed calibration re-derives its emulators and must get the same bits whatever OMP_NUM_THREADS.
target_compile_definitions(dd_calibrate PRIVATE EIGEN_DONT_PARALLELIZE)
target_link_libraries(dd_calibrate
  PUBLIC dd_calib dd_gp
  PRIVATE PkgConfig::NLOPT tomlplusplus::tomlplusplus dd_solver)  # dd_solver: headers that calib's writers include

add_executable(dem-calibrate ../apps/dem_calibrate.cpp)
target_link_libraries(dem-calibrate PRIVATE dd_calibrate CLI11::CLI11)
set_target_properties(dem-calibrate PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
