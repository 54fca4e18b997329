#pragma once
/// The checked-in table of every case-file key: type, default, allowed range, unit, meaning.
#include <limits>
#include <string>
#include <vector>

namespace dd {

enum class KeyKind { kDouble, kInt, kBool, kString, kDoubleList };

struct KeySpec {
  std::string path;       ///< dotted, e.g. "particles.density_kg_m3"
  KeyKind kind;
  bool required;
  std::string default_toml;  ///< TOML literal used when the key is absent (optional keys only)
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;
  std::vector<std::string> choices;  ///< allowed strings (empty: any)
  std::string help;
};

const std::vector<KeySpec>& case_schema();

}  // namespace dd
