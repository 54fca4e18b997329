# Fuzz targets for the parsers (docs/architecture.md, "Reliability"), one fuzz_<name>.cpp each, built two ways:
# - with -DDD_BUILD_FUZZ=ON and clang: libFuzzer executables fuzz_<name> (scripts/fuzz.sh configures, builds and
#   runs them). The libraries get -fsanitize=fuzzer-no-link (coverage) and AddressSanitizer + UBSan from the
#   top-level CMakeLists.txt; the targets link libFuzzer's main.
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -DDD_BUILD_FUZZ=ON -DDD_BUILD_TESTS=OFF -DDD_BUILD_BENCH=OFF
# - otherwise (any compiler, the ordinary libraries): fuzz_smoke_<name> with smoke_main.cpp, and one CTest each
#   (fuzz_smoke_<name>) that runs the target on its seeds (seeds.txt) and a fixed number of their mutations.
set(DD_FUZZ_TARGETS case_toml measurements_toml design_toml calibration_toml results_csv liggghts_dump run_file
  checkpoint)
# Mutations per smoke test: a few seconds each on one core of the CI machine (run_file forks per input).
set(DD_FUZZ_SMOKE_MUTATIONS case_toml=10000 measurements_toml=5000 design_toml=5000 calibration_toml=5000
  results_csv=5000 liggghts_dump=3000 run_file=100 checkpoint=2000)

function(dd_fuzz_link target name)
  target_link_libraries(${target} PRIVATE dd_calib dd_postproc dd_solver tomlplusplus::tomlplusplus)
  if(name STREQUAL "calibration_toml")
    target_link_libraries(${target} PRIVATE dd_calibrate)
  endif()
  target_compile_definitions(${target} PRIVATE
    DD_SMALL_CASE="${PROJECT_SOURCE_DIR}/data/cases/small.toml" DD_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
endfunction()

if(DD_BUILD_FUZZ)
  foreach(name ${DD_FUZZ_TARGETS})
    add_executable(fuzz_${name} fuzz_${name}.cpp)
    target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    dd_fuzz_link(fuzz_${name} ${name})
  endforeach()
  return()
endif()

# The generated seeds: a heap run file and its LIGGGHTS dump.
set(heap_h5 ${CMAKE_CURRENT_BINARY_DIR}/seeds/heap.h5)
set(heap_dump ${CMAKE_CURRENT_BINARY_DIR}/seeds/heap.dump)
add_custom_command(OUTPUT ${heap_h5} ${heap_dump}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/seeds
  COMMAND dem-angles synth-heap --radius-mm 12 --out ${heap_h5} --dump ${heap_dump} > /dev/null
  DEPENDS dem-angles
  COMMENT "Fuzz smoke seeds: dem-angles synth-heap")
add_custom_target(fuzz_smoke_seeds ALL DEPENDS ${heap_h5} ${heap_dump})

add_library(dd_fuzz_smoke_main STATIC smoke_main.cpp)

file(STRINGS seeds.txt seed_lines REGEX "^[a-z]")
foreach(line ${seed_lines})
  string(REPLACE " " ";" words "${line}")
  list(POP_FRONT words name)
  set(globs ${words} tests/fuzz/corpus/${name}/*)
  list(TRANSFORM globs PREPEND ${PROJECT_SOURCE_DIR}/)
  file(GLOB seeds CONFIGURE_DEPENDS ${globs})
  if(name STREQUAL "run_file")
    list(APPEND seeds ${heap_h5})
  elseif(name STREQUAL "liggghts_dump")
    list(APPEND seeds ${heap_dump})
  endif()
  if(NOT seeds)
    message(FATAL_ERROR "tests/fuzz/seeds.txt: no seed files for ${name}")
  endif()
  set(mutations "")
  foreach(pair ${DD_FUZZ_SMOKE_MUTATIONS})
    if(pair MATCHES "^${name}=([0-9]+)$")
      set(mutations ${CMAKE_MATCH_1})
    endif()
  endforeach()
  add_executable(fuzz_smoke_${name} fuzz_${name}.cpp)
  dd_fuzz_link(fuzz_smoke_${name} ${name})
  target_link_libraries(fuzz_smoke_${name} PRIVATE dd_fuzz_smoke_main)
  add_dependencies(fuzz_smoke_${name} fuzz_smoke_seeds)
  add_test(NAME fuzz_smoke_${name} COMMAND fuzz_smoke_${name} --mutations ${mutations} ${seeds})
  set_tests_properties(fuzz_smoke_${name} PROPERTIES LABELS "fuzz" TIMEOUT 120)
endforeach()
