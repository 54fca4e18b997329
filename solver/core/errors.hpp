#pragma once
/// Typed errors of the solver library. Libraries throw; CLI mains map them to exit codes.
#include <stdexcept>
#include <string>

namespace dd {

/// Exit codes of the solver's CLIs (docs/architecture.md "Exit codes", which says where the other tools differ).
enum ExitCode : int {
  kExitOk = 0,
  kExitFailure = 1,        ///< unexpected internal error
  kExitConfigError = 2,    ///< bad case file, bad option, bad input data
  kExitPhysicsError = 3,   ///< a guard stopped an unstable run (NaN, overlap, lost particles, implosion)
  kExitIoError = 4,        ///< a file could not be read or written
  kExitInterrupted = 5,    ///< stopped by a signal after writing a checkpoint; resume with --resume
};

/// A case file, an override or an option is wrong: names file, key, line and allowed range.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A run became unphysical; the message names the cause and the parameters.
class PhysicsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Reading or writing a file failed.
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A run stopped on request (signal) after writing its checkpoint.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace dd
