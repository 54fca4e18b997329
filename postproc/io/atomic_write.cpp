#include "postproc/io/atomic_write.hpp"

#include <filesystem>
#include <fstream>

#include "postproc/errors.hpp"

namespace dd::postproc {

namespace fs = std::filesystem;

std::string temp_path_for(const std::string& path) {
  const fs::path p(path);
  return (p.parent_path() / ("." + p.stem().string() + ".part" + p.extension().string())).string();
}

void commit_temp(const std::string& temp, const std::string& path) {
  std::error_code ec;
  fs::rename(temp, path, ec);
  if (ec) {
    fs::remove(temp, ec);
    throw IoError(path, "cannot write output (rename of temporary failed)");
  }
}

void write_text_atomic(const std::string& path, const std::string& content) {
  const std::string tmp = temp_path_for(path);
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw IoError(path, "cannot create output file");
    out << content;
    out.flush();
    if (!out) {
      out.close();
      std::error_code ec;
      fs::remove(tmp, ec);
      throw IoError(path, "write failed");
    }
  }
  commit_temp(tmp, path);
}

}  // namespace dd::postproc
