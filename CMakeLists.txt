cmake_minimum_required(VERSION 3.25)
project(drawdown_dem VERSION 0.1.0 LANGUAGES C CXX)  # C: FindHDF5 try-compiles a C test

# Release by default: the solver is useless unoptimised.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

option(DD_BUILD_TESTS "Build the Catch2 test suites" ON)
option(DD_BUILD_BENCH "Build the benchmark programs in bench/" ON)
option(DD_BUILD_FUZZ "Build the libFuzzer targets in tests/fuzz/ (clang only; scripts/fuzz.sh)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
if(DD_BUILD_FUZZ)
  # Every library instrumented for coverage and checked by the sanitizers; tests/fuzz/ links libFuzzer's main.
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "DD_BUILD_FUZZ needs clang (CC=clang CXX=clang++), for libFuzzer")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()
# Every CLI lands in build/ (dem-sweep finds dem-run beside itself).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(CLI11 QUIET)
find_package(tomlplusplus QUIET)

set(DD_VERSION ${PROJECT_VERSION})

# Dependency order is the data flow: solver <- postproc <- calib.
add_subdirectory(solver)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/postproc/CMakeLists.txt)
  add_subdirectory(postproc)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/calib/CMakeLists.txt)
  add_subdirectory(calib)
endif()
if(DD_BUILD_FUZZ AND NOT DD_BUILD_TESTS)  # with the tests, tests/CMakeLists.txt adds it
  add_subdirectory(tests/fuzz)
endif()
if(DD_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()

if(DD_BUILD_TESTS)
  enable_testing()
  find_package(Catch2 2 REQUIRED)
  include(Catch)
  add_subdirectory(tests)
endif()
