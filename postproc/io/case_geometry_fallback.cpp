// TEMPORARY (delete at merge): stand-in for the solver's dd::load_apparatus_geometry from
// solver/case/case_file.hpp. postproc/CMakeLists.txt compiles this file only while solver/case/case_file.cpp
// does not exist. Reads just the `[apparatus]` table; missing keys keep the ApparatusGeometry defaults.
#include <toml++/toml.h>

#include <sstream>

#include "postproc/errors.hpp"
#include "postproc/io/case_geometry.hpp"

namespace dd {

ApparatusGeometry load_apparatus_geometry(const std::string& case_path) {
  toml::table tbl;
  try {
    tbl = toml::parse_file(case_path);
  } catch (const toml::parse_error& e) {
    throw postproc::InputError(case_path, std::string(e.description()), static_cast<long>(e.source().begin.line));
  }
  ApparatusGeometry g;
  const toml::table* app = tbl["apparatus"].as_table();
  if (!app) return g;
  struct Key {
    const char* name;
    double ApparatusGeometry::*member;
  };
  const Key keys[] = {{"upper_width_m", &ApparatusGeometry::upper_width_m},
                      {"upper_depth_m", &ApparatusGeometry::upper_depth_m},
                      {"upper_height_m", &ApparatusGeometry::upper_height_m},
                      {"fill_height_m", &ApparatusGeometry::fill_height_m},
                      {"slot_width_m", &ApparatusGeometry::slot_width_m},
                      {"lower_width_m", &ApparatusGeometry::lower_width_m},
                      {"lower_depth_m", &ApparatusGeometry::lower_depth_m},
                      {"lower_drop_m", &ApparatusGeometry::lower_drop_m}};
  for (const auto& k : keys) {
    const toml::node* n = app->get(k.name);
    if (!n) continue;
    const auto v = n->value<double>();
    const long line = static_cast<long>(n->source().begin.line);
    if (!v) throw postproc::InputError(case_path, std::string("[apparatus] ") + k.name + " must be a number (m)", line);
    if (!(*v > 0.0)) {
      std::ostringstream s;
      s << "[apparatus] " << k.name << " = " << *v << " must be > 0 m";
      throw postproc::InputError(case_path, s.str(), line);
    }
    g.*k.member = *v;
  }
  return g;
}

}  // namespace dd
