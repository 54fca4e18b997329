#include "postproc/io/atomic_write.hpp"

#include <filesystem>

#include "postproc/errors.hpp"
#include "solver/core/errors.hpp"
#include "solver/io/safe_file.hpp"

namespace dd::postproc {

namespace fs = std::filesystem;

std::string temp_path_for(const std::string& path) {
  const fs::path p(path);
  return (p.parent_path() / ("." + p.stem().string() + ".part" + p.extension().string())).string();
}

void commit_temp(const std::string& temp, const std::string& path) {
  try {
    dd::io::publish(temp, path);
  } catch (const dd::IoError& e) {
    throw as_postproc_io_error(path, e);
  }
}

void write_text_atomic(const std::string& path, const std::string& content) {
  const std::string tmp = temp_path_for(path);
  try {
    dd::io::write_bytes_checked(tmp, content, path);
  } catch (const dd::IoError& e) {
    throw as_postproc_io_error(path, e);
  }
  commit_temp(tmp, path);
}

IoError as_postproc_io_error(const std::string& path, const std::exception& e) {
  std::string what = e.what();
  if (what.rfind(path + ": ", 0) == 0) what = what.substr(path.size() + 2);
  return IoError(path, what);
}

}  // namespace dd::postproc
