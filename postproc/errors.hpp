#pragma once
/// Typed errors of dd_postproc. Every error names the file (and line where known) and the problem, so the CLI
/// can print one clear line. They are the dd:: error types (solver/core/errors.hpp) with a place: InputError is a
/// dd::ConfigError (exit 2), IoError a dd::IoError (exit 4).
#include <stdexcept>
#include <string>

#include "solver/core/errors.hpp"

namespace dd::postproc {

/// What every postproc error has: the file, the line and the problem; what() reads "FILE[:LINE]: PROBLEM".
/// A base of InputError and IoError (next to their dd:: type), so one catch takes every postproc error.
class Error {
 public:
  virtual ~Error() = default;
  virtual const char* what() const noexcept = 0;
  virtual int exit_code() const noexcept = 0;
  const std::string& file() const { return file_; }
  const std::string& problem() const { return problem_; }
  long line() const { return line_; }  ///< 1-based line in the file, -1 if not applicable

 protected:
  Error(const std::string& file, const std::string& problem, long line);
  /// "FILE[:LINE]: PROBLEM", the message of the dd:: type.
  static std::string compose(const std::string& file, const std::string& problem, long line);

 private:
  std::string file_;
  std::string problem_;
  long line_;
};

/// The content of an input or configuration is bad (malformed, truncated, missing a column, degenerate).
class InputError : public dd::ConfigError, public Error {
 public:
  InputError(const std::string& file, const std::string& problem, long line = -1)
      : dd::ConfigError(compose(file, problem, line)), postproc::Error(file, problem, line) {}
  const char* what() const noexcept override { return dd::ConfigError::what(); }
  int exit_code() const noexcept override { return dd::ConfigError::exit_code(); }
};

/// An input could be read but contains nothing measurable (e.g. no material found in an image).
class NoMaterialError : public InputError {
 public:
  using InputError::InputError;
};

/// A file cannot be opened, read or written at all (missing, permissions, disk full).
class IoError : public dd::IoError, public Error {
 public:
  IoError(const std::string& file, const std::string& problem, long line = -1)
      : dd::IoError(compose(file, problem, line)), postproc::Error(file, problem, line) {}
  const char* what() const noexcept override { return dd::IoError::what(); }
  int exit_code() const noexcept override { return dd::IoError::exit_code(); }
};

}  // namespace dd::postproc
