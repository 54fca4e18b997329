# One Catch2 executable per library; each folder registers its own tests with catch_discover_tests. fuzz/: the fuzz
# targets, as CTest smoke runs (or, with -DDD_BUILD_FUZZ=ON, as libFuzzer executables). cli/: every tool's exit
# codes (docs/errors.md).
add_library(dd_test_main STATIC test_main.cpp)
target_link_libraries(dd_test_main PUBLIC Catch2::Catch2)
target_compile_definitions(dd_test_main PUBLIC
  DD_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DD_BINARY_DIR="${PROJECT_BINARY_DIR}")

foreach(suite solver postproc calib diagnose fuzz cli)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${suite}/CMakeLists.txt)
    add_subdirectory(${suite})
  endif()
endforeach()
