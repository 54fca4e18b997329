# Benchmark programs (not tests): throughput of dd::Simulation and the settled-bed energy probe.
# LIGGGHTS is used only by the scripts in this folder, never linked.
add_executable(bench_solver bench_solver.cpp)
target_link_libraries(bench_solver PRIVATE dd_solver)
set_target_properties(bench_solver PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

add_executable(settled_energy settled_energy.cpp)
target_link_libraries(settled_energy PRIVATE dd_solver)
set_target_properties(settled_energy PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

add_executable(bench_isa bench_isa.cpp)
target_link_libraries(bench_isa PRIVATE dd_solver)
set_target_properties(bench_isa PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

add_executable(bench_core_latency bench_core_latency.cpp)
target_link_libraries(bench_core_latency PRIVATE dd_solver CLI11::CLI11)
set_target_properties(bench_core_latency PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

add_executable(bench_cpu_speed bench_cpu_speed.cpp)
target_link_libraries(bench_cpu_speed PRIVATE dd_solver CLI11::CLI11)
set_target_properties(bench_cpu_speed PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
