add_executable(solver_tests
  case_file_test.cpp
  contact_invariance_test.cpp
  drawdown_test.cpp
  energy_test.cpp
  guards_test.cpp
  hertz_impact_test.cpp
  oblique_impact_test.cpp
  restitution_test.cpp
  rolling_test.cpp
  sjkr_test.cpp)
target_link_libraries(solver_tests PRIVATE dd_solver dd_test_main)
target_compile_definitions(solver_tests PRIVATE DEM_RUN_EXE="$<TARGET_FILE:dem-run>")
add_dependencies(solver_tests dem-run)
# Passive waiting: CTest runs suites side by side on few cores, where spinning OpenMP threads starve each other.
catch_discover_tests(solver_tests PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
