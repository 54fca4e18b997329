#include "tests/postproc/test_helpers.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <sys/wait.h>

namespace dd::postproc::test {

std::string fresh_dir(const std::string& name) {
  const std::filesystem::path p = std::filesystem::path(DD_BINARY_DIR) / "test-out" / "postproc" / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p.string();
}

void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

int run_cli(const std::string& args, const std::string& log_path) {
  const std::string cmd = std::string("\"") + DEM_ANGLES_EXE + "\" " + args + " > \"" + log_path + "\" 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace dd::postproc::test
