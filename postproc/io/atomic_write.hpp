#pragma once
/// Output files appear complete or not at all: everything is written to a temporary name beside the target and
/// renamed when complete.
#include <exception>
#include <string>

#include "postproc/errors.hpp"

namespace dd::postproc {

/// Temporary name beside `path` that keeps its extension (so image writers pick the format): dir/.NAME.part.EXT
std::string temp_path_for(const std::string& path);

/// Renames a finished temporary file onto `path`; IoError (and the temporary removed) on failure.
void commit_temp(const std::string& temp, const std::string& path);

/// Writes text to `path` atomically (every write, the fsync and the close checked: dd::io::write_bytes_checked);
/// IoError on failure, and neither `path` nor the temporary left behind.
void write_text_atomic(const std::string& path, const std::string& content);

/// The problem of a solver-level error (dd::IoError, "PATH: PROBLEM") as an IoError of this library naming `path`.
IoError as_postproc_io_error(const std::string& path, const std::exception& e);

}  // namespace dd::postproc
