#pragma once
/// Output files appear complete or not at all: everything is written to a temporary name beside the target and
/// renamed when complete.
#include <string>

namespace dd::postproc {

/// Temporary name beside `path` that keeps its extension (so image writers pick the format): dir/.NAME.part.EXT
std::string temp_path_for(const std::string& path);

/// Renames a finished temporary file onto `path`; IoError (and the temporary removed) on failure.
void commit_temp(const std::string& temp, const std::string& path);

/// Writes text to `path` atomically; IoError on failure.
void write_text_atomic(const std::string& path, const std::string& content);

}  // namespace dd::postproc
