# libFuzzer targets for the parsers (docs/architecture.md, "Reliability"), built only with -DDD_BUILD_FUZZ=ON and clang:
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -DDD_BUILD_FUZZ=ON -DDD_BUILD_TESTS=OFF -DDD_BUILD_BENCH=OFF
# scripts/fuzz.sh configures, builds and runs them. The libraries get -fsanitize=fuzzer-no-link (coverage) and
# AddressSanitizer + UBSan from the top-level CMakeLists.txt; the targets link libFuzzer's main.
set(DD_FUZZ_TARGETS case_toml measurements_toml design_toml results_csv liggghts_dump run_file checkpoint)
foreach(name ${DD_FUZZ_TARGETS})
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${name} PRIVATE dd_calib dd_postproc dd_solver tomlplusplus::tomlplusplus)
endforeach()
target_compile_definitions(fuzz_checkpoint PRIVATE DD_SMALL_CASE="${PROJECT_SOURCE_DIR}/data/cases/small.toml")
