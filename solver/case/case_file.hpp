#pragma once
/// Reading case files (TOML): every key is checked against the schema in case_schema.cpp.
#include <string>
#include <vector>

#include "solver/case/case_config.hpp"

namespace dd {

/// Parses and validates a case file; `overrides` are "dotted.key=value" with TOML values.
/// Throws ConfigError naming the file, key, line (where known) and allowed range.
CaseConfig load_case(const std::string& path, const std::vector<std::string>& overrides = {});

/// Same from TOML text (used for the case stored inside run files and checkpoints).
CaseConfig load_case_text(const std::string& toml_text, const std::string& source_name,
                          const std::vector<std::string>& overrides = {});

/// The apparatus of a case file, for the post-processing tools.
ApparatusGeometry load_apparatus_geometry(const std::string& case_path);

/// The schema as Markdown (docs/case-file.md is generated from it by `dem-run --print-schema`).
std::string case_schema_markdown();

}  // namespace dd
