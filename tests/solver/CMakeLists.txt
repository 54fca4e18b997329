# Solver tests that need neither LIGGGHTS nor a GPU.
add_executable(solver_tests liggghts_io_test.cpp settled_bed_energy_test.cpp)
target_link_libraries(solver_tests PRIVATE dd_solver dd_test_main)
target_include_directories(solver_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
catch_discover_tests(solver_tests)
target_compile_definitions(solver_tests PRIVATE DEM_IMPORT_LIGGGHTS="$<TARGET_FILE:dem-import-liggghts>")
add_dependencies(solver_tests dem-import-liggghts)
