#pragma once
#include <string>

namespace dd::postproc::test {

/// A fresh empty folder under the build tree for one test (removed and recreated).
std::string fresh_dir(const std::string& name);

/// Writes bytes to a file.
void write_file(const std::string& path, const std::string& bytes);

/// Runs the built dem-angles with the given arguments (stdout/stderr to FILE.log); returns its exit code.
int run_cli(const std::string& args, const std::string& log_path);

}  // namespace dd::postproc::test
