add_executable(solver_tests
  capillary_test.cpp
  candidate_rolling_test.cpp
  case_file_test.cpp
  cohesion_registry_test.cpp
  consolidation_test.cpp
  contact_batch_test.cpp
  contact_invariance_test.cpp
  contact_memory_test.cpp
  drawdown_test.cpp
  end_of_discharge_test.cpp
  fill_compaction_test.cpp
  energy_test.cpp
  guards_test.cpp
  hertz_impact_test.cpp
  liggghts_io_test.cpp
  liggghts_packing_test.cpp
  luding_test.cpp
  neighbor_list_test.cpp
  oblique_impact_test.cpp
  restitution_test.cpp
  rolling_test.cpp
  settled_bed_energy_test.cpp
  sjkr_test.cpp
  team_barrier_test.cpp
  threading_test.cpp
  reliability_test.cpp)
target_link_libraries(solver_tests PRIVATE dd_solver dd_test_main)
target_compile_definitions(solver_tests PRIVATE DEM_RUN_EXE="$<TARGET_FILE:dem-run>"
  DEM_IMPORT_LIGGGHTS="$<TARGET_FILE:dem-import-liggghts>")
add_dependencies(solver_tests dem-run dem-import-liggghts)
# Passive waiting: CTest runs suites side by side on few cores, where spinning OpenMP threads starve each other.
# A time limit, so that a barrier that hangs fails its test instead of holding CI.
catch_discover_tests(solver_tests EXTRA_ARGS --warn NoTests PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE" TIMEOUT 600)
# The [threads] cases again with the waiting left at its default: the solver's own spinning barrier in the time step
# (sim/team_barrier.hpp; PASSIVE above selects the OpenMP barrier there).
add_test(NAME solver_threads_spin_barrier COMMAND solver_tests "[threads]")
set_tests_properties(solver_threads_spin_barrier PROPERTIES ENVIRONMENT_MODIFICATION "OMP_WAIT_POLICY=unset:"
  TIMEOUT 600)
