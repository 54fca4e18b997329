#pragma once
/// Typed exceptions of dd_calib. Bad input is a dd::ConfigError (exit 2) that names the file; a file that cannot be
/// read or written is a dd::IoError (exit 4), a stop signal dd::Interrupted (5), both thrown as they are
/// (solver/core/errors.hpp, docs/errors.md).
#include <stdexcept>
#include <string>

#include "solver/core/errors.hpp"

namespace dd::calib {

/// Bad user input: a design, measurement or results file that cannot be parsed or is inconsistent, a bad option.
class InputError : public dd::ConfigError {
 public:
  InputError(const std::string& file, const std::string& what)
      : dd::ConfigError(file.empty() ? what : file + ": " + what), file_(file) {}
  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

/// A failure while running, spawning or reading run files, not the user's input nor a file operation (exit 1).
class RunError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace dd::calib
