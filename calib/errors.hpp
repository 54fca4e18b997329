#pragma once
/// Typed exceptions of dd_calib. Each carries the file (and key or line) it is about, so a CLI can print one
/// clear line and exit 2 (bad input) or 1 (a run or I/O failure).
#include <stdexcept>
#include <string>

namespace dd::calib {

/// Bad user input: a design, measurement or results file that cannot be parsed or is inconsistent.
class InputError : public std::runtime_error {
 public:
  InputError(const std::string& file, const std::string& what)
      : std::runtime_error(file.empty() ? what : file + ": " + what), file_(file) {}
  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

/// A failure while running, spawning or reading run files (not the user's input).
class RunError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace dd::calib
