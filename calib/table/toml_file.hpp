#pragma once
/// Reading a TOML input of the calib tools (design, diagnosis, measurement, calibration file) with its errors
/// typed as docs/errors.md has them.
#include <string>
#include <toml++/toml.h>

namespace dd::calib {

/// Parses the TOML file at `path`, a regular file of at most 16 MiB (not /dev/zero, not a folder). Throws
/// dd::IoError if it cannot be opened or read, dd::ConfigError if it is no regular file or too large, and
/// InputError "PATH: line N: PROBLEM" on a syntax error; `what` names the file in the first two ("design file").
toml::table read_toml_file(const std::string& path, const std::string& what = "TOML file");

}  // namespace dd::calib
