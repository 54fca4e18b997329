#pragma once
// Shared by the libFuzzer targets (docs/architecture.md, "Reliability"): the parsers take paths, so each input is
// written to a file of this process first. A target catches only the typed errors a parser documents; anything
// else (a crash, a sanitizer report, another exception, bad_alloc) is a finding.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <string>

namespace dd::fuzz {

/// Writes the input to /tmp/dd-fuzz-<pid>-<name> and returns that path (the same file for every input).
inline std::string input_file(const uint8_t* data, size_t size, const std::string& name) {
  const std::string path = "/tmp/dd-fuzz-" + std::to_string(::getpid()) + "-" + name;
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data),
                                                                static_cast<std::streamsize>(size));
  return path;
}

}  // namespace dd::fuzz
