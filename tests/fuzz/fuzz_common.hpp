#pragma once
// Shared by the fuzz targets (docs/architecture.md, "Reliability"): the parsers take paths, so each input is
// written to a file of this process first. A target catches only the typed errors a parser documents; anything
// else (a crash, a sanitizer report, another exception, bad_alloc) is a finding.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

namespace dd::fuzz {

/// This process's scratch folder, TMPDIR/dd-fuzz-<pid>/ (created at the first call, removed at a normal exit).
inline const std::filesystem::path& scratch_dir() {
  struct Dir {
    std::filesystem::path path;
    Dir() : path(std::filesystem::temp_directory_path() / ("dd-fuzz-" + std::to_string(::getpid()))) {
      std::filesystem::create_directories(path);
    }
    ~Dir() {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  };
  static const Dir dir;
  return dir.path;
}

/// Writes the input to `name` in the scratch folder and returns that path (the same file for every input).
inline std::string input_file(const uint8_t* data, size_t size, const std::string& name) {
  const std::string path = (scratch_dir() / name).string();
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data),
                                                                static_cast<std::streamsize>(size));
  return path;
}

}  // namespace dd::fuzz
