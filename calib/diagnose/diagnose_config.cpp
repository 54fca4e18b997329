// Diagnosis file (docs/diagnose.md "Diagnosis file"): base case, seeds, decision thresholds, candidates, and the
// synthetic truth for the generator.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <set>
#include <toml++/toml.h>

#include "calib/diagnose/diagnose.hpp"
#include "calib/errors.hpp"
#include "calib/sweep/design.hpp"
#include "calib/table/toml_file.hpp"

namespace dd::calib {

namespace {

void check_keys(const toml::table& t, const std::set<std::string>& allowed, const std::string& file,
                const std::string& ctx) {
  for (const auto& [k, v] : t) {
    const std::string key(k.str());
    if (!allowed.count(key)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      const auto line = v.source().begin.line;
      throw InputError(file, "line " + std::to_string(line) + ": unknown key '" + (ctx.empty() ? "" : ctx + ".") +
                                 key + "' (allowed: " + list + ")");
    }
  }
}

double number(const toml::node& n, const std::string& file, const std::string& key) {
  if (auto v = n.value<double>()) return *v;
  throw InputError(file, "line " + std::to_string(n.source().begin.line) + ": key '" + key + "' must be a number");
}

// A range's bound as people write it ("100", not the shortest round-trip form "1e+02" of value_text).
std::string bound_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

double number_in(const toml::table& t, const char* key, double def, double lo, double hi, const std::string& file,
                 const std::string& ctx) {
  const toml::node* n = t.get(key);
  if (!n) return def;
  const double v = number(*n, file, ctx + "." + key);
  if (!(v >= lo && v <= hi))
    throw InputError(file, "line " + std::to_string(n->source().begin.line) + ": " + ctx + "." + key + " = " +
                               value_text(v) + " outside [" + bound_text(lo) + ", " + bound_text(hi) + "]");
  return v;
}

std::vector<double> numbers(const toml::node* n, const std::string& file, const std::string& key) {
  std::vector<double> out;
  if (!n) return out;
  const toml::array* a = n->as_array();
  if (!a) throw InputError(file, "line " + std::to_string(n->source().begin.line) + ": " + key + " must be an array");
  for (const auto& e : *a) out.push_back(number(e, file, key));
  return out;
}

std::vector<int> seeds(const toml::table& t, const char* key, std::vector<int> def, const std::string& file) {
  const toml::node* n = t.get(key);
  if (!n) return def;
  std::vector<int> out;
  for (double v : numbers(n, file, std::string("seeds.") + key)) {
    if (v < 0 || v != static_cast<int>(v)) throw InputError(file, std::string("seeds.") + key + ": seeds are integers >= 0");
    out.push_back(static_cast<int>(v));
  }
  if (out.empty()) throw InputError(file, std::string("seeds.") + key + " is empty");
  return out;
}

std::map<std::string, std::string> key_values(const toml::node* n, const std::string& file, const std::string& ctx) {
  std::map<std::string, std::string> out;
  if (!n) return out;
  const toml::table* t = n->as_table();
  if (!t) throw InputError(file, ctx + " must be a table of case keys, e.g. { \"contact.ced_j_m3\" = 3e5 }");
  for (const auto& [k, v] : *t) {
    if (v.is_string()) out[std::string(k.str())] = *v.value<std::string>();
    else if (v.is_boolean()) out[std::string(k.str())] = *v.value<bool>() ? "true" : "false";
    else out[std::string(k.str())] = value_text(number(v, file, ctx + "." + std::string(k.str())));
  }
  return out;
}

/// The word at t[key], one of `allowed` (`def` when absent). Throws InputError naming the line, the key and the
/// words allowed.
std::string word(const toml::table& t, const char* key, const std::string& def,
                 const std::vector<std::string>& allowed, const std::string& file, const std::string& ctx) {
  const toml::node* n = t.get(key);
  if (!n) return def;
  const auto v = n->value<std::string>();
  const std::string line = "line " + std::to_string(n->source().begin.line) + ": ";
  if (!v) throw InputError(file, line + ctx + "." + key + " must be a string");
  std::string list;
  for (const auto& a : allowed) {
    if (a == *v) return *v;
    list += (list.empty() ? "" : ", ") + a;
  }
  throw InputError(file, line + ctx + "." + key + " = \"" + *v + "\" (allowed: " + list + ")");
}

/// surrogate.log_keys: an array of distinct key names (whether each is a varying base key, with values > 0, is
/// checked once the base sweep is read: check_log_keys).
std::vector<std::string> log_keys(const toml::node* n, const std::string& path) {
  std::vector<std::string> out;
  if (!n) return out;
  const std::string line = "line " + std::to_string(n->source().begin.line) + ": ";
  const toml::array* a = n->as_array();
  if (!a)
    throw InputError(path, line + "surrogate.log_keys must be an array of base keys, e.g. [\"contact.ced_j_m3\"]");
  for (const auto& e : *a) {
    const auto v = e.value<std::string>();
    if (!v) throw InputError(path, line + "surrogate.log_keys must be an array of strings (base keys)");
    if (std::find(out.begin(), out.end(), *v) != out.end())
      throw InputError(path, line + "surrogate.log_keys names '" + *v + "' twice");
    out.push_back(*v);
  }
  return out;
}

/// [surrogate]: kind grid (multilinear on a full grid) or gp, and the GP's mean, kernel and log-scaled keys.
SurrogateOptions surrogate(const toml::table& root, const std::string& path) {
  SurrogateOptions o;
  const toml::node* node = root.get("surrogate");
  if (!node) return o;
  const toml::table* t = node->as_table();
  if (!t) throw InputError(path, "line " + std::to_string(node->source().begin.line) + ": surrogate must be a table");
  check_keys(*t, {"kind", "mean", "kernel", "log_keys"}, path, "surrogate");
  const bool gp = word(*t, "kind", "grid", {"grid", "gp"}, path, "surrogate") == "gp";
  o.kind = gp ? SurrogateKind::gp : SurrogateKind::grid;
  for (const char* k : {"mean", "kernel", "log_keys"})
    if (const toml::node* n = t->get(k); n && o.kind == SurrogateKind::grid)
      throw InputError(path, "line " + std::to_string(n->source().begin.line) + ": surrogate." + k +
                                 " applies to kind = \"gp\" only (kind is \"grid\")");
  o.mean = parse_gp_mean(word(*t, "mean", "linear", {"linear", "constant"}, path, "surrogate"));
  o.kernel = parse_gp_kernel(word(*t, "kernel", "matern52", {"matern52", "sqexp"}, path, "surrogate"));
  o.log_keys = log_keys(t->get("log_keys"), path);
  return o;
}

/// [[out_of_family]]: each a name and the case keys it changes. A key a candidate varies or switches on, or a key of
/// the [synth] truth (a base parameter the fit moves), would make the effect a member of the family: refused.
std::vector<OutOfFamily> out_of_family(const toml::table& root, const DiagnoseConfig& c, const std::string& path) {
  std::vector<OutOfFamily> out;
  const toml::node* node = root.get("out_of_family");
  if (!node) return out;
  const toml::array* arr = node->as_array();
  if (!arr) throw InputError(path, "line " + std::to_string(node->source().begin.line) +
                                       ": out_of_family must be an array of tables ([[out_of_family]])");
  std::set<std::string> names;
  for (const auto& cand : c.candidates) names.insert(cand.name);
  for (size_t i = 0; i < arr->size(); ++i) {
    const std::string ctx = "out_of_family[" + std::to_string(i) + "]";
    const toml::table* t = (*arr)[i].as_table();
    if (!t) throw InputError(path, ctx + " must be a table");
    const std::string line = "line " + std::to_string(t->source().begin.line) + ": ";
    check_keys(*t, {"name", "description", "set"}, path, ctx);
    OutOfFamily o;
    o.name = (*t)["name"].value_or(std::string());
    if (o.name.empty()) throw InputError(path, line + ctx + " needs a name");
    if (!names.insert(o.name).second)
      throw InputError(path, line + ctx + ": name '" + o.name + "' is already a candidate's or out_of_family's");
    o.description = (*t)["description"].value_or(std::string());
    o.set = key_values(t->get("set"), path, ctx + ".set");
    if (o.set.empty())
      throw InputError(path, line + ctx + ".set must name at least one case key, e.g. { \"walls.friction\" = 0.8 }");
    for (const auto& [k, v] : o.set) {
      for (const auto& cand : c.candidates)
        if (k == cand.key || cand.on.count(k))
          throw InputError(path, line + ctx + ".set: '" + k + "' is a key of candidate " + cand.name +
                                     " (allowed: keys no candidate varies or switches on)");
      if (c.truth.count(k))
        throw InputError(path, line + ctx + ".set: '" + k + "' is a key of [synth] truth, a base parameter " +
                                   "(allowed: keys outside the base model)");
    }
    out.push_back(o);
  }
  return out;
}

}  // namespace

DiagnoseConfig read_diagnose_config(const std::string& path) {
  const toml::table root = read_toml_file(path, "diagnosis file");
  check_keys(root,
             {"base_case", "seeds", "decision", "noise_floor", "angles", "delta", "surrogate", "candidate",
              "out_of_family", "synth"},
             path, "");
  DiagnoseConfig c;
  c.source = path;
  const auto base = root["base_case"].value<std::string>();
  if (!base) throw InputError(path, "missing key 'base_case'");
  namespace fs = std::filesystem;
  fs::path bp(*base);
  if (bp.is_relative()) bp = fs::absolute(fs::path(path)).parent_path() / bp;
  c.base_case = bp.lexically_normal().string();
  std::error_code ec;  // a name too long for the filesystem does not exist either
  if (!fs::exists(c.base_case, ec)) throw InputError(path, "base_case '" + c.base_case + "' does not exist");

  if (const toml::table* s = root["seeds"].as_table()) {
    check_keys(*s, {"noise", "delta", "confirm"}, path, "seeds");
    c.noise_seeds = seeds(*s, "noise", c.noise_seeds, path);
    c.delta_seeds = seeds(*s, "delta", {c.noise_seeds.front()}, path);
    c.confirm_seeds = seeds(*s, "confirm", c.confirm_seeds, path);
  }
  if (c.noise_seeds.size() < 2) throw InputError(path, "seeds.noise needs at least 2 seeds (the scatter is measured)");
  for (int s : c.delta_seeds) {
    bool found = false;
    for (int n : c.noise_seeds) found |= n == s;
    if (!found) throw InputError(path, "seeds.delta must be a subset of seeds.noise (paired runs share a seed)");
  }
  if (const toml::table* d = root["decision"].as_table()) {
    check_keys(*d, {"min_base_error", "min_rel_gain", "min_abs_gain", "min_abs_gain_surrogate",
                    "min_rel_gain_surrogate", "confirm_scatter", "confirm_top", "confirm_sigma"},
               path, "decision");
    if (const toml::node* n = d->get("confirm_scatter")) {
      const auto v = n->value<std::string>();
      const std::string line = "line " + std::to_string(n->source().begin.line) + ": ";
      if (!v || (*v != "base_optimum" && *v != "own_runs"))
        throw InputError(path, line + "decision.confirm_scatter must be \"base_optimum\" or \"own_runs\"");
      c.confirm_own_scatter = *v == "own_runs";
    }
    if (const toml::node* n = d->get("confirm_sigma")) {
      const auto v = n->value<std::string>();
      const std::string line = "line " + std::to_string(n->source().begin.line) + ": ";
      if (!v || (*v != "noise" && *v != "with_fit"))
        throw InputError(path, line + "decision.confirm_sigma must be \"noise\" or \"with_fit\"");
      c.confirm_sigma_with_fit = *v == "with_fit";
    }
    const double top = number_in(*d, "confirm_top", c.confirm_top, 1, 10, path, "decision");
    if (top != static_cast<int>(top)) throw InputError(path, "decision.confirm_top must be a whole number in [1, 10]");
    c.confirm_top = static_cast<int>(top);
    c.min_base_error = number_in(*d, "min_base_error", c.min_base_error, 0, 100, path, "decision");
    c.min_rel_gain = number_in(*d, "min_rel_gain", c.min_rel_gain, 0, 1, path, "decision");
    c.min_abs_gain = number_in(*d, "min_abs_gain", c.min_abs_gain, 0, 100, path, "decision");
    c.min_abs_gain_surrogate = c.min_abs_gain;
    c.min_rel_gain_surrogate = number_in(*d, "min_rel_gain_surrogate", c.min_rel_gain, 0, 1, path, "decision");
    c.min_abs_gain_surrogate =
        number_in(*d, "min_abs_gain_surrogate", c.min_abs_gain_surrogate, 0, 100, path, "decision");
  }
  if (const toml::table* f = root["noise_floor"].as_table()) {
    check_keys(*f, {"mass_rel", "angle_deg"}, path, "noise_floor");  // mass_rel also floors the flow rate
    c.rel_noise_floor = number_in(*f, "mass_rel", c.rel_noise_floor, 0, 1, path, "noise_floor");
    c.abs_noise_floor_deg = number_in(*f, "angle_deg", c.abs_noise_floor_deg, 0, 90, path, "noise_floor");
  }
  c.angles.band_width_diameters = 0.5;  // scaled-down rigs: few particles per slope
  if (const toml::table* a = root["angles"].as_table()) {
    check_keys(*a, {"band_width_diameters", "slice_thickness_diameters", "max_speed_m_s"}, path, "angles");
    c.angles.band_width_diameters = number_in(*a, "band_width_diameters", 0.5, 0.05, 10, path, "angles");
    c.angles.slice_thickness_diameters = number_in(*a, "slice_thickness_diameters", 4.0, 0.5, 100, path, "angles");
    c.angles.max_speed_m_s = number_in(*a, "max_speed_m_s", 0.2, 0, 1e9, path, "angles");
  }
  if (const toml::table* t = root["delta"].as_table()) {
    check_keys(*t, {"angles"}, path, "delta");
    if (const toml::node* n = t->get("angles")) {
      const auto v = n->value<std::string>();
      const std::string line = "line " + std::to_string(n->source().begin.line) + ": ";
      if (!v) throw InputError(path, line + "delta.angles must be a string");
      if (*v == "per_opening") c.angle_delta = AngleDelta::per_opening;
      else if (*v == "mean") c.angle_delta = AngleDelta::mean;
      else if (*v == "linear") c.angle_delta = AngleDelta::linear;
      else throw InputError(path, line + "delta.angles = \"" + *v + "\" (allowed: per_opening, mean, linear)");
    }
  }
  c.surrogate = surrogate(root, path);
  const toml::array* cands = root["candidate"].as_array();
  if (!cands || cands->empty()) throw InputError(path, "no [[candidate]] tables");
  std::set<std::string> names;
  for (size_t i = 0; i < cands->size(); ++i) {
    const std::string ctx = "candidate[" + std::to_string(i) + "]";
    const toml::table* t = (*cands)[i].as_table();
    if (!t) throw InputError(path, ctx + " must be a table");
    check_keys(*t, {"name", "description", "key", "unit", "base", "levels", "on", "synth_range", "scale_with"}, path,
               ctx);
    Candidate k;
    k.name = (*t)["name"].value_or(std::string());
    k.key = (*t)["key"].value_or(std::string());
    if (k.name.empty() || k.key.empty()) throw InputError(path, ctx + " needs name and key");
    if (!names.insert(k.name).second) throw InputError(path, ctx + ": candidate name '" + k.name + "' given twice");
    k.description = (*t)["description"].value_or(std::string());
    k.unit = (*t)["unit"].value_or(std::string("-"));
    if (const toml::node* b = t->get("base")) {
      if (auto s = b->value<std::string>()) {
        if (s->size() < 2 || (*s)[0] != '=') throw InputError(path, ctx + ".base must be a number or \"=KEY\"");
        k.base = *s;
      } else {
        k.base = value_text(number(*b, path, ctx + ".base"));
      }
    } else {
      k.base = "0";
    }
    k.levels = numbers(t->get("levels"), path, ctx + ".levels");
    if (k.levels.empty()) throw InputError(path, ctx + ".levels must list at least one strength");
    k.on = key_values(t->get("on"), path, ctx + ".on");
    k.scale_with = (*t)["scale_with"].value_or(std::string());
    const auto r = numbers(t->get("synth_range"), path, ctx + ".synth_range");
    if (!r.empty()) {
      if (r.size() != 2 || !(r[1] >= r[0])) throw InputError(path, ctx + ".synth_range must be [lo, hi] with hi >= lo");
      k.synth_lo = r[0];
      k.synth_hi = r[1];
      // The fit clamps a candidate's strength to the span of its base and levels (the delta is only measured
      // there), so a hidden strength beyond the largest level could never be fitted.
      const double top = *std::max_element(k.levels.begin(), k.levels.end());
      if (k.synth_hi > top)
        throw InputError(path, "line " + std::to_string(t->get("synth_range")->source().begin.line) + ": " + ctx +
                                   ".synth_range = [" + bound_text(r[0]) + ", " + bound_text(r[1]) +
                                   "] reaches beyond the largest level " + bound_text(top) +
                                   " (allowed: hi <= max(levels); the fit cannot reach a larger strength)");
    }
    c.candidates.push_back(k);
  }
  if (const toml::table* s = root["synth"].as_table()) {
    check_keys(*s, {"truth", "seeds", "mass_noise_rel", "angle_noise_deg", "rate_noise_rel"}, path, "synth");
    c.synth_rate_noise_rel = number_in(*s, "rate_noise_rel", c.synth_rate_noise_rel, 0, 1, path, "synth");
    c.truth = key_values(s->get("truth"), path, "synth.truth");
    c.synth_seeds = seeds(*s, "seeds", c.synth_seeds, path);
    c.synth_mass_noise_rel = number_in(*s, "mass_noise_rel", c.synth_mass_noise_rel, 0, 1, path, "synth");
    c.synth_angle_noise_deg = number_in(*s, "angle_noise_deg", c.synth_angle_noise_deg, 0, 45, path, "synth");
  }
  c.out_of_family = out_of_family(root, c, path);
  return c;
}

const OutOfFamily& find_out_of_family(const DiagnoseConfig& c, const std::string& name) {
  std::string names;
  for (const auto& o : c.out_of_family) {
    if (o.name == name) return o;
    names += (names.empty() ? "" : ", ") + o.name;
  }
  throw InputError(c.source, "no [[out_of_family]] entry named '" + name + "' (allowed: " +
                                 (names.empty() ? "none, the file has no [[out_of_family]] table" : names) + ")");
}

}  // namespace dd::calib
