#include "calib/table/measurements.hpp"

#include <cmath>
#include <toml++/toml.h>

#include <cstdint>

#include "calib/errors.hpp"
#include "calib/table/toml_file.hpp"

namespace dd::calib {

const char* key_of(Observable o) {
  switch (o) {
    case Observable::mass_loss: return "mass_loss_kg";
    case Observable::shear_angle: return "shear_angle_deg";
    case Observable::flow_rate: return "flow_rate_kg_s";
    default: return "aor_deg";
  }
}

const char* label_of(Observable o) {
  switch (o) {
    case Observable::mass_loss: return "mass loss (kg)";
    case Observable::shear_angle: return "shear angle (°)";
    case Observable::flow_rate: return "flow rate (kg/s)";
    default: return "angle of repose (°)";
  }
}

namespace {

std::string at_line(const toml::node& n) { return "line " + std::to_string(n.source().begin.line) + ": "; }

double number(const toml::node* n, const std::string& file, const std::string& key) {
  if (!n) throw InputError(file, "missing key '" + key + "'");
  if (!n->is_number()) throw InputError(file, at_line(*n) + "key '" + key + "' must be a number");
  const double v = *n->value<double>();
  if (!std::isfinite(v)) throw InputError(file, at_line(*n) + "key '" + key + "' must be a finite number");
  return v;
}

/// An optional key of a given type: absent gives `fallback`; present with another type is an error (use = "false",
/// a string, is not the boolean false, and silently reading it as "used" hid the mistake).
double number_or(const toml::node* n, double fallback, const std::string& file, const std::string& key) {
  return n ? number(n, file, key) : fallback;
}

bool boolean_or(const toml::node* n, bool fallback, const std::string& file, const std::string& key) {
  if (!n) return fallback;
  if (!n->is_boolean()) throw InputError(file, at_line(*n) + "key '" + key + "' must be true or false (not quoted)");
  return *n->value<bool>();
}

std::int64_t integer_or(const toml::node* n, std::int64_t fallback, const std::string& file, const std::string& key) {
  if (!n) return fallback;
  if (!n->is_integer()) throw InputError(file, at_line(*n) + "key '" + key + "' must be an integer");
  return *n->value<std::int64_t>();
}

Target parse_target(const toml::table& t, Observable o, double rel_tol, std::optional<double> override_tol,
                    double std_factor, const std::string& file, const std::string& ctx) {
  Target tg;
  tg.observable = o;
  tg.mean = number(t.get("mean"), file, ctx + ".mean");
  tg.use = boolean_or(t.get("use"), true, file, ctx + ".use");
  if (t.contains("tol")) {
    tg.half_width = number(t.get("tol"), file, ctx + ".tol");
  } else if (t.contains("tol_rel")) {
    tg.half_width = number(t.get("tol_rel"), file, ctx + ".tol_rel") * std::abs(tg.mean);
  } else if (t.contains("std")) {
    tg.half_width = std_factor * number(t.get("std"), file, ctx + ".std");
  } else {
    tg.half_width = override_tol.value_or(rel_tol) * std::abs(tg.mean);
  }
  if (!(tg.half_width > 0)) throw InputError(file, ctx + ": band half-width must be > 0");
  if (t.contains("rep_std")) {
    tg.rep_std = number(t.get("rep_std"), file, ctx + ".rep_std");
    if (!(tg.rep_std >= 0)) throw InputError(file, ctx + ".rep_std must be >= 0");
    const std::int64_t reps = integer_or(t.get("reps"), 3, file, ctx + ".reps");
    if (reps < 1 || reps > 1000000) throw InputError(file, ctx + ".reps must be in 1..1000000");
    tg.reps = static_cast<int>(reps);
  }
  return tg;
}

}  // namespace

Measurements read_measurements(const std::string& path, std::optional<double> rel_tol_override) {
  const toml::table root = read_toml_file(path, "measurement file");
  Measurements m;
  m.source = path;
  const toml::table* band = root.get_as<toml::table>("band");
  if (root.contains("band") && !band) throw InputError(path, "[band] must be a table");
  m.rel_tol = number_or(band ? band->get("rel_tol") : nullptr, 0.10, path, "band.rel_tol");
  const double std_factor = number_or(band ? band->get("std_factor") : nullptr, 1.0, path, "band.std_factor");
  if (rel_tol_override) m.rel_tol = *rel_tol_override;
  const toml::array* ops = root["opening"].as_array();
  if (!ops || ops->empty()) throw InputError(path, "no [[opening]] tables");
  for (size_t i = 0; i < ops->size(); ++i) {
    const toml::table* t = (*ops)[i].as_table();
    const std::string ctx = "opening[" + std::to_string(i) + "]";
    if (!t) throw InputError(path, ctx + " must be a table");
    OpeningMeasurement om;
    om.slot_width_m = number(t->get("slot_width_m"), path, ctx + ".slot_width_m");
    om.arched = boolean_or(t->get("arched"), false, path, ctx + ".arched");
    for (Observable o : kObservables) {
      const toml::node* n = t->get(key_of(o));
      if (!n) continue;
      const toml::table* ot = n->as_table();
      const std::string octx = ctx + "." + key_of(o);
      if (!ot) throw InputError(path, octx + " must be a table {mean = ..., tol_rel = ...}");
      om.targets.push_back(parse_target(*ot, o, m.rel_tol, rel_tol_override, std_factor, path, octx));
    }
    m.openings.push_back(om);
  }
  return m;
}

}  // namespace dd::calib
