#pragma once
/// The error types of every library and the exit codes of every tool (docs/errors.md). Libraries throw; each CLI
/// main ends with `return dd::report_error(TOOL, e)`, so one type gives one code in every tool.
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace dd {

/// Exit codes of all tools (docs/errors.md).
enum ExitCode : int {
  kExitOk = 0,
  kExitFailure = 1,        ///< internal error (any exception not below)
  kExitRunFailed = 1,      ///< dem-sweep run / run-one: a run failed (its row is marked failed)
  kExitConfigError = 2,    ///< bad input: case, design, measurement or calibration file content, key, option
  kExitPhysicsError = 3,   ///< a guard stopped an unstable run (NaN, overlap, lost particles, implosion)
  kExitIoError = 4,        ///< a file could not be read or written (missing, permissions, disk full)
  kExitInterrupted = 5,    ///< stopped by SIGINT/SIGTERM; dem-run writes a checkpoint first (resume with --resume)
};

/// Base of the typed errors: each type names its exit code, so mains need not know the types.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  virtual int exit_code() const noexcept = 0;
};

/// Bad input: a case, design, measurement or calibration file (its content), a key, an override or an option.
/// The message names the file, key, line and allowed range.
class ConfigError : public Error {
 public:
  using Error::Error;
  int exit_code() const noexcept override { return kExitConfigError; }
};

/// A run became unphysical; the message names the cause and the parameters.
class PhysicsError : public Error {
 public:
  using Error::Error;
  int exit_code() const noexcept override { return kExitPhysicsError; }
};

/// Reading or writing a file failed (a named input that is missing or unreadable, a full disk, a failed rename).
class IoError : public Error {
 public:
  using Error::Error;
  int exit_code() const noexcept override { return kExitIoError; }
};

/// Work stopped on request (SIGINT, SIGTERM); what could be kept (a checkpoint, finished runs) is kept.
class Interrupted : public Error {
 public:
  using Error::Error;
  int exit_code() const noexcept override { return kExitInterrupted; }
};

/// The exit code for an exception: a dd::Error's own, 4 for a std::filesystem error, else 1 (internal).
inline int exit_code_of(const std::exception& e) {
  if (const auto* typed = dynamic_cast<const Error*>(&e)) return typed->exit_code();
  if (dynamic_cast<const std::filesystem::filesystem_error*>(&e)) return kExitIoError;
  return kExitFailure;
}

/// Prints `TOOL: MESSAGE` (one line) to stderr and returns the exit code of `e`.
inline int report_error(const char* tool, const std::exception& e) {
  std::fprintf(stderr, "%s: %s\n", tool, e.what());
  return exit_code_of(e);
}

}  // namespace dd
