#include "solver/case/case_file.hpp"

#include <cmath>
#include <fstream>
#include <sstream>
#include <toml++/toml.h>

#include "solver/case/case_schema.hpp"
#include "solver/contact/cohesion_registry.hpp"
#include "solver/core/errors.hpp"
#include "solver/io/safe_file.hpp"

namespace dd {
namespace {

const KeySpec* find_key(const std::string& path) {
  for (const auto& k : case_schema())
    if (k.path == path) return &k;
  return nullptr;
}

bool is_table_prefix(const std::string& path) {
  for (const auto& k : case_schema())
    if (k.path.compare(0, path.size() + 1, path + ".") == 0) return true;
  return false;
}

std::string where(const std::string& file, const toml::node& node) {
  const auto& src = node.source();
  if (src.begin.line == 0) return file + " (override)";
  return file + ":" + std::to_string(src.begin.line);
}

std::string range_text(const KeySpec& k) {
  std::ostringstream os;
  if (!k.choices.empty()) {
    os << "one of";
    for (const auto& c : k.choices) os << " \"" << c << "\"";
    return os.str();
  }
  os << (k.min_exclusive ? "(" : "[") << k.min << ", " << k.max << "]";
  return os.str();
}

const char* kind_text(KeyKind kind) {
  switch (kind) {
    case KeyKind::kDouble: return "a number";
    case KeyKind::kInt: return "an integer";
    case KeyKind::kBool: return "true or false";
    case KeyKind::kString: return "a string";
    case KeyKind::kDoubleList: return "a list of numbers";
  }
  return "?";
}

bool in_range(const KeySpec& k, double v) {
  if (!std::isfinite(v)) return false;
  if (k.min_exclusive ? v <= k.min : v < k.min) return false;
  return v <= k.max;
}

/// Checks one present value against its spec; appends a message to `errors` when wrong.
void check_value(const KeySpec& k, const toml::node& node, const std::string& file,
                 std::vector<std::string>& errors) {
  auto bad = [&](const std::string& what) {
    errors.push_back(where(file, node) + ": key '" + k.path + "' " + what);
  };
  switch (k.kind) {
    case KeyKind::kDouble: {
      auto v = node.value<double>();
      if (!node.is_number() || !v) return bad(std::string("must be ") + kind_text(k.kind));
      if (!in_range(k, *v)) bad("= " + std::to_string(*v) + " outside " + range_text(k) + " (" + k.help + ")");
      return;
    }
    case KeyKind::kInt: {
      if (!node.is_integer()) return bad(std::string("must be ") + kind_text(k.kind));
      double v = static_cast<double>(*node.value<std::int64_t>());
      if (!in_range(k, v)) bad("= " + std::to_string(static_cast<long long>(v)) + " outside " + range_text(k));
      return;
    }
    case KeyKind::kBool:
      if (!node.is_boolean()) bad(std::string("must be ") + kind_text(k.kind));
      return;
    case KeyKind::kString: {
      if (!node.is_string()) return bad(std::string("must be ") + kind_text(k.kind));
      if (k.choices.empty()) return;
      const auto s = *node.value<std::string>();
      for (const auto& c : k.choices)
        if (c == s) return;
      bad("= \"" + s + "\" is not " + range_text(k));
      return;
    }
    case KeyKind::kDoubleList: {
      const auto* arr = node.as_array();
      if (!arr) return bad(std::string("must be ") + kind_text(k.kind));
      for (const auto& e : *arr) {
        auto v = e.value<double>();
        if (!e.is_number() || !v) return bad("must hold numbers only");
        if (!in_range(k, *v)) return bad("holds " + std::to_string(*v) + " outside " + range_text(k));
      }
      return;
    }
  }
}

void collect_unknown(const toml::table& tbl, const std::string& prefix, const std::string& file,
                     std::vector<std::string>& errors) {
  for (const auto& [key, node] : tbl) {
    const std::string path = prefix.empty() ? std::string(key.str()) : prefix + "." + std::string(key.str());
    if (find_key(path)) continue;
    if (const auto* sub = node.as_table(); sub && is_table_prefix(path)) {
      collect_unknown(*sub, path, file, errors);
      continue;
    }
    errors.push_back(where(file, node) + ": unknown key '" + path + "' (see docs/case-file.md)");
  }
}

toml::table* ensure_table(toml::table& root, const std::string& path) {
  toml::table* t = &root;
  std::size_t start = 0;
  while (start < path.size()) {
    const auto dot = path.find('.', start);
    const std::string part = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    auto* next = t->get(part);
    if (!next) next = &t->insert_or_assign(part, toml::table{}).first->second;
    if (!next->is_table()) throw ConfigError("key '" + path + "': '" + part + "' is a value, not a table");
    t = next->as_table();
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return t;
}

void set_path(toml::table& root, const std::string& path, toml::node&& value) {
  const auto dot = path.rfind('.');
  toml::table* parent = dot == std::string::npos ? &root : ensure_table(root, path.substr(0, dot));
  const std::string leaf = dot == std::string::npos ? path : path.substr(dot + 1);
  toml::node* v = &value;
  if (auto* a = v->as_array()) parent->insert_or_assign(leaf, std::move(*a));
  else if (auto* t = v->as_table()) parent->insert_or_assign(leaf, std::move(*t));
  else if (auto* f = v->as_floating_point()) parent->insert_or_assign(leaf, f->get());
  else if (auto* i = v->as_integer()) parent->insert_or_assign(leaf, i->get());
  else if (auto* b = v->as_boolean()) parent->insert_or_assign(leaf, b->get());
  else if (auto* s = v->as_string()) parent->insert_or_assign(leaf, s->get());
  else throw ConfigError("key '" + path + "': unsupported value type");
}

toml::node_view<toml::node> at(toml::table& t, const std::string& path) { return t.at_path(path); }

void apply_override(toml::table& root, const std::string& file, const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError(file + ": override '" + text + "' must have the form key=value");
  const std::string key = text.substr(0, eq);
  const std::string value = text.substr(eq + 1);
  if (!find_key(key)) throw ConfigError(file + ": override '" + text + "': unknown key '" + key + "'");
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    // Bare words are taken as strings, so `--set contact.rolling_model=epsd2` works without quotes.
    try {
      parsed = toml::parse("v = \"" + value + "\"");
    } catch (const toml::parse_error& e) {
      throw ConfigError(file + ": override '" + text + "': value is not valid TOML: " + std::string(e.description()));
    }
  }
  set_path(root, key, std::move(*parsed.get("v")));
}

double num(toml::table& t, const std::string& p) { return *at(t, p).value<double>(); }
std::int64_t integer(toml::table& t, const std::string& p) { return *at(t, p).value<std::int64_t>(); }
bool flag(toml::table& t, const std::string& p) { return *at(t, p).value<bool>(); }
std::string str(toml::table& t, const std::string& p) { return *at(t, p).value<std::string>(); }
std::vector<double> list(toml::table& t, const std::string& p) {
  std::vector<double> out;
  for (const auto& e : *at(t, p).as_array()) out.push_back(*e.value<double>());
  return out;
}

WallMaterial read_wall(toml::table& t, const std::string& prefix, const WallMaterial& base) {
  WallMaterial w = base;
  auto get = [&](const char* key, double& dst) {
    auto v = at(t, prefix + "." + key);
    if (v) dst = *v.value<double>();
  };
  get("youngs_modulus_pa", w.youngs_modulus_pa);
  get("poisson_ratio", w.poisson_ratio);
  get("restitution", w.restitution);
  get("friction", w.friction);
  get("rolling_friction", w.rolling_friction);
  get("aed_j_m3", w.aed_j_m3);
  return w;
}

RollingModel parse_rolling(const std::string& s) {
  if (s == "cdt") return RollingModel::kCdt;
  if (s == "epsd") return RollingModel::kEpsd;
  if (s == "epsd2") return RollingModel::kEpsd2;
  return RollingModel::kNone;
}

CaseConfig build_config(toml::table& t) {
  CaseConfig c;
  c.seed = static_cast<std::uint64_t>(integer(t, "run.seed"));
  auto& p = c.particles;
  p.density_kg_m3 = num(t, "particles.density_kg_m3");
  p.youngs_modulus_pa = num(t, "particles.youngs_modulus_pa");
  p.poisson_ratio = num(t, "particles.poisson_ratio");
  p.restitution = num(t, "particles.restitution");
  p.radius_distribution = str(t, "particles.radius_distribution");
  p.radius_min_m = num(t, "particles.radius_min_m");
  p.radius_max_m = num(t, "particles.radius_max_m");
  p.radii_m = list(t, "particles.radii_m");
  p.number_fractions = list(t, "particles.number_fractions");
  auto& k = c.contact;
  k.friction_pp = num(t, "contact.friction_pp");
  k.rolling_model = parse_rolling(str(t, "contact.rolling_model"));
  k.rolling_friction = num(t, "contact.rolling_friction");
  k.rolling_viscous_damping = num(t, "contact.rolling_viscous_damping");
  const std::string rh = str(t, "contact.rolling_history");
  k.rolling_history = rh == "torque_liggghts" ? RollingHistory::kTorqueLiggghts
                      : rh == "rotation"      ? RollingHistory::kRotation
                                              : RollingHistory::kTorqueProjected;
  k.cohesion_model = contact::parse_model<CohesionModel>("contact.cohesion_model", str(t, "contact.cohesion_model"),
                                                          contact::CohesionModels{});
  k.ced_j_m3 = num(t, "contact.ced_j_m3");
  k.cohesion_reduces_limits = flag(t, "contact.cohesion_reduces_limits");
  k.pair_memory_clearing = str(t, "contact.pair_memory_clearing") == "rebuild" ? PairMemoryClearing::kAtRebuild
                                                                              : PairMemoryClearing::kAtSeparation;
  k.wall_memory_reset_at_opening = flag(t, "contact.wall_memory_reset_at_opening");
  k.rolling_cohesion_weight = num(t, "contact.rolling_cohesion_weight");
  k.capillary_model = contact::parse_model<CapillaryModel>("contact.capillary_model", str(t, "contact.capillary_model"),
                                                            contact::BridgeModels{});
  k.capillary_surface_tension_n_m = num(t, "contact.capillary_surface_tension_n_m");
  k.capillary_contact_angle_deg = num(t, "contact.capillary_contact_angle_deg");
  k.capillary_liquid_fraction = num(t, "contact.capillary_liquid_fraction");
  k.luding_loading_stiffness_n_m = num(t, "contact.luding_loading_stiffness_n_m");
  k.luding_unloading_stiffness_n_m = num(t, "contact.luding_unloading_stiffness_n_m");
  k.luding_adhesion_stiffness_n_m = num(t, "contact.luding_adhesion_stiffness_n_m");
  k.consolidation_coefficient = num(t, "contact.consolidation_coefficient");
  c.walls = read_wall(t, "walls", WallMaterial{});
  c.walls_upper_box = read_wall(t, "walls.upper_box", c.walls);
  c.walls_flaps = read_wall(t, "walls.flaps", c.walls);
  c.walls_lower_box = read_wall(t, "walls.lower_box", c.walls);
  auto& a = c.apparatus;
  a.upper_width_m = num(t, "apparatus.upper_width_m");
  a.upper_depth_m = num(t, "apparatus.upper_depth_m");
  a.upper_height_m = num(t, "apparatus.upper_height_m");
  a.fill_height_m = num(t, "apparatus.fill_height_m");
  a.slot_width_m = num(t, "apparatus.slot_width_m");
  a.lower_width_m = num(t, "apparatus.lower_width_m");
  a.lower_depth_m = num(t, "apparatus.lower_depth_m");
  a.lower_drop_m = num(t, "apparatus.lower_drop_m");
  auto& f = c.fill;
  f.particle_count = integer(t, "fill.particle_count");
  f.packing_fraction = num(t, "fill.packing_fraction");
  f.settle_ke_per_mass_j_kg = num(t, "fill.settle_ke_per_mass_j_kg");
  f.settle_min_time_s = num(t, "fill.settle_min_time_s");
  f.settle_max_time_s = num(t, "fill.settle_max_time_s");
  f.packing_file = str(t, "fill.packing_file");
  f.compaction = str(t, "fill.compaction");
  f.compaction_friction_factor = num(t, "fill.compaction_friction_factor");
  c.time.rayleigh_fraction = num(t, "time.rayleigh_fraction");
  c.time.dt_s = num(t, "time.dt_s");
  c.time.flow_time_s = num(t, "time.flow_time_s");
  c.stop.when_discharged = flag(t, "stop.when_discharged");
  c.stop.snapshot_when_discharged = flag(t, "stop.snapshot_when_discharged");
  c.stop.hold_time_s = num(t, "stop.hold_time_s");
  c.stop.ke_per_mass_j_kg = num(t, "stop.ke_per_mass_j_kg");
  c.stop.mass_rate_fraction_per_s = num(t, "stop.mass_rate_fraction_per_s");
  auto& o = c.output;
  o.loadcell_interval_s = num(t, "output.loadcell_interval_s");
  o.snapshot_times_s = list(t, "output.snapshot_times_s");
  o.vtk = flag(t, "output.vtk");
  o.checkpoint_interval_s = num(t, "output.checkpoint_interval_s");
  o.arching_mass_fraction = num(t, "output.arching_mass_fraction");
  c.guards.max_overlap_fraction = num(t, "guards.max_overlap_fraction");
  c.guards.implosion_overlap_limit = num(t, "guards.implosion_overlap_limit");
  c.guards.check_interval_steps = integer(t, "guards.check_interval_steps");
  return c;
}

/// Relations between keys that a per-key range cannot express.
void cross_check(const CaseConfig& c, const std::string& file, std::vector<std::string>& errors) {
  auto err = [&](const std::string& s) { errors.push_back(file + ": " + s); };
  const auto& p = c.particles;
  if (p.radius_distribution == "uniform") {
    if (!(p.radius_min_m > 0) || !(p.radius_max_m >= p.radius_min_m))
      err("particles.radius_min_m and radius_max_m must satisfy 0 < radius_min_m <= radius_max_m for "
          "radius_distribution = \"uniform\"");
  } else {
    double sum = 0;
    for (double x : p.number_fractions) sum += x;
    if (p.radii_m.empty() || p.radii_m.size() != p.number_fractions.size())
      err("particles.radii_m and number_fractions must be non-empty lists of equal length for \"discrete\"");
    else if (std::abs(sum - 1.0) > 1e-6)
      err("particles.number_fractions must sum to 1 (sum = " + std::to_string(sum) + ")");
    for (double r : p.radii_m)
      if (!(r > 0)) err("particles.radii_m must hold radii > 0");
  }
  const auto& a = c.apparatus;
  if (a.slot_width_m >= a.upper_width_m) err("apparatus.slot_width_m must be smaller than apparatus.upper_width_m");
  if (a.fill_height_m > a.upper_height_m) err("apparatus.fill_height_m must not exceed apparatus.upper_height_m");
  if (a.lower_width_m < a.slot_width_m) err("apparatus.lower_width_m must be at least apparatus.slot_width_m");
  if (c.fill.compaction != "none" && !c.fill.packing_file.empty())
    err("fill.compaction = \"" + c.fill.compaction + "\" compacts a new fill; a fill.packing_file is settled already: "
        "set one of them");
  if (c.fill.settle_max_time_s < c.fill.settle_min_time_s)
    err("fill.settle_max_time_s must be at least fill.settle_min_time_s");
  const auto& k = c.contact;
  if (k.luding_unloading_stiffness_n_m < k.luding_loading_stiffness_n_m)
    err("contact.luding_unloading_stiffness_n_m = " + std::to_string(k.luding_unloading_stiffness_n_m) +
        " N/m must be at least contact.luding_loading_stiffness_n_m = " +
        std::to_string(k.luding_loading_stiffness_n_m) + " N/m (unloading is stiffer than loading)");
}

}  // namespace

CaseConfig load_case_text(const std::string& text, const std::string& file, const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    throw ConfigError(file + ":" + std::to_string(e.source().begin.line) + ": TOML syntax error: " +
                      std::string(e.description()));
  }
  for (const auto& o : overrides) apply_override(root, file, o);

  std::vector<std::string> errors;
  collect_unknown(root, "", file, errors);
  for (const auto& k : case_schema()) {
    auto node = at(root, k.path);
    if (node) {
      check_value(k, *node.node(), file, errors);
    } else if (k.required) {
      errors.push_back(file + ": missing required key '" + k.path + "' (" + k.help + ", allowed " + range_text(k) + ")");
    } else if (!k.default_toml.empty()) {
      auto parsed = toml::parse("v = " + k.default_toml);
      set_path(root, k.path, std::move(*parsed.get("v")));
    }
  }
  if (!errors.empty()) {
    std::string msg = errors.front();
    for (std::size_t i = 1; i < errors.size(); ++i) msg += "\n" + errors[i];
    throw ConfigError(msg);
  }
  CaseConfig c = build_config(root);
  cross_check(c, file, errors);
  if (!errors.empty()) {
    std::string msg = errors.front();
    for (std::size_t i = 1; i < errors.size(); ++i) msg += "\n" + errors[i];
    throw ConfigError(msg);
  }
  std::ostringstream os;
  os << root;
  c.resolved_toml = os.str();
  c.source_path = file;
  c.overrides = overrides;
  return c;
}

CaseConfig load_case(const std::string& path, const std::vector<std::string>& overrides) {
  // A regular file of at most 16 MiB: /dev/zero or a FIFO as the case is a clear error, not a read for ever.
  return load_case_text(io::read_input_file(path, std::uint64_t{1} << 24, "case file"), path, overrides);
}

ApparatusGeometry load_apparatus_geometry(const std::string& case_path) { return load_case(case_path).apparatus; }

std::string case_schema_markdown() {
  std::ostringstream os;
  os << "| key | type | required | default | allowed | meaning |\n|---|---|---|---|---|---|\n";
  for (const auto& k : case_schema()) {
    os << "| `" << k.path << "` | " << kind_text(k.kind) << " | " << (k.required ? "yes" : "no") << " | "
       << (k.default_toml.empty() ? "" : "`" + k.default_toml + "`") << " | "
       << (k.kind == KeyKind::kBool ? std::string("") : range_text(k)) << " | " << k.help << " |\n";
  }
  return os.str();
}

const char* to_string(RollingModel m) {
  switch (m) {
    case RollingModel::kNone: return "none";
    case RollingModel::kCdt: return "cdt";
    case RollingModel::kEpsd: return "epsd";
    case RollingModel::kEpsd2: return "epsd2";
  }
  return "?";
}
const char* to_string(CohesionModel m) {
  const char* name = contact::model_name(m, contact::CohesionModels{});
  return name ? name : "?";
}

const char* to_string(CapillaryModel m) {
  const char* name = contact::model_name(m, contact::BridgeModels{});
  return name ? name : "?";
}

const char* to_string(RollingHistory m) {
  switch (m) {
    case RollingHistory::kTorqueLiggghts: return "torque_liggghts";
    case RollingHistory::kTorqueProjected: return "torque_projected";
    default: return "rotation";
  }
}

}  // namespace dd
