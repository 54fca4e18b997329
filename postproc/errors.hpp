#pragma once
/// Typed errors of dd_postproc. Every error names the file (and line where known) and the problem, so the CLI
/// can print one clear line and map the type to an exit code (InputError -> 2, IoError -> 4).
#include <stdexcept>
#include <string>

namespace dd::postproc {

/// Base of all postproc errors: what() reads "FILE[:LINE]: PROBLEM".
class Error : public std::runtime_error {
 public:
  Error(const std::string& file, const std::string& problem, long line = -1);
  const std::string& file() const { return file_; }
  const std::string& problem() const { return problem_; }
  long line() const { return line_; }  ///< 1-based line in the file, -1 if not applicable

 private:
  std::string file_;
  std::string problem_;
  long line_;
};

/// The content of an input or configuration is bad (malformed, truncated, missing a column, degenerate).
class InputError : public Error {
 public:
  using Error::Error;
};

/// An input could be read but contains nothing measurable (e.g. no material found in an image).
class NoMaterialError : public InputError {
 public:
  using InputError::InputError;
};

/// A file cannot be opened, read or written at all (missing, permissions, disk full).
class IoError : public Error {
 public:
  using Error::Error;
};

}  // namespace dd::postproc
