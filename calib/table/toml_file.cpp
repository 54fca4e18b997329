#include "calib/table/toml_file.hpp"

#include <cstdint>

#include "calib/errors.hpp"
#include "solver/io/safe_file.hpp"

namespace dd::calib {

toml::table read_toml_file(const std::string& path, const std::string& what) {
  const std::string text = dd::io::read_input_file(path, std::uint64_t{1} << 24, what);
  try {
    return toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    throw InputError(path, "line " + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  }
}

}  // namespace dd::calib
