# dd_solver: contact laws, walls, integrator, case files, run files. No image or calibration code here.
add_library(dd_solver
  case/case_file.cpp
  case/case_schema.cpp
  contact/contact_batch.cpp
  geometry/apparatus.cpp
  io/h5.cpp
  io/safe_file.cpp
  io/liggghts_export.cpp
  io/liggghts_import.cpp
  io/run_file.cpp
  run/drawdown_run.cpp
  run/fill_compaction.cpp
  run/setup.cpp
  sim/insertion.cpp
  sim/neighbor_list.cpp
  sim/particles.cpp
  sim/simulation.cpp
  sim/time_step.cpp)
# The repository root: every include in the tree is written from it ("solver/...", "postproc/...", "calib/...").
target_include_directories(dd_solver PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(dd_solver PRIVATE DD_VERSION="${DD_VERSION}")
target_link_libraries(dd_solver
  PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX ${HDF5_C_LIBRARIES}
  PRIVATE tomlplusplus::tomlplusplus)
target_include_directories(dd_solver PUBLIC ${HDF5_C_INCLUDE_DIRS})
target_compile_options(dd_solver PRIVATE $<$<CONFIG:Release>:-O3>)
# sqrt without the errno branch (same results: only errno is left unset), so it inlines and folds.
target_compile_options(dd_solver PRIVATE -fno-math-errno)
# The batch kernel computes both sides of its selects; -fno-trapping-math lets the compiler do that in vector
# registers (no FP exception flags are read anywhere; roundings and operation order are unchanged).
# -ffp-contract=off: its AVX-512 copy would otherwise fuse multiplies and adds (AVX-512F has FMA), and round
# differently from the scalar law (tests/solver/contact_batch_test.cpp fails without it).
set_source_files_properties(contact/contact_batch.cpp PROPERTIES COMPILE_OPTIONS "-fno-trapping-math;-ffp-contract=off")

add_executable(dem-run apps/dem_run.cpp)
target_link_libraries(dem-run PRIVATE dd_solver CLI11::CLI11)

add_executable(dem-import-liggghts apps/dem_import_liggghts.cpp)
target_link_libraries(dem-import-liggghts PRIVATE dd_solver CLI11::CLI11)
