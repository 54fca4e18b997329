// Calibration file (docs/calibrate.md "Calibration file"): parsed whole and validated before anything is written.
#include "calib/calibrate/config.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <toml++/toml.h>

#include "calib/errors.hpp"
#include "calib/sweep/design.hpp"
#include "calib/table/toml_file.hpp"

namespace dd::calib {

namespace fs = std::filesystem;

double CalParameter::value(double u) const {
  return log ? std::exp(std::log(lo) + u * (std::log(hi) - std::log(lo))) : lo + u * (hi - lo);
}

double CalParameter::unit(double v) const {
  return log ? (std::log(v) - std::log(lo)) / (std::log(hi) - std::log(lo)) : (v - lo) / (hi - lo);
}

std::string CalParameter::name() const {
  const size_t dot = key.find_last_of('.');
  return dot == std::string::npos ? key : key.substr(dot + 1);
}

int CalibrationConfig::wave_runs(int pts, int replicates) const {
  return int(openings.size()) * (pts + replicates * int(replicate_seeds.size()));
}

namespace {

/// Reads one file's keys with the file name and line numbers in every error.
struct Reader {
  std::string file;

  [[noreturn]] void fail(const toml::node* n, const std::string& what) const {
    const std::string at = n ? "line " + std::to_string(n->source().begin.line) + ": " : "";
    throw InputError(file, at + what);
  }

  void check_keys(const toml::table& t, const std::set<std::string>& allowed, const std::string& ctx) const {
    for (const auto& [k, v] : t) {
      if (allowed.count(std::string(k.str()))) continue;
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(&v, "unknown key '" + (ctx.empty() ? "" : ctx + ".") + std::string(k.str()) + "' (allowed: " + list + ")");
    }
  }

  static std::string text(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
  }

  double number(const toml::node& n, const std::string& key) const {
    if (auto v = n.value<double>()) return *v;
    fail(&n, "key '" + key + "' must be a number");
  }

  double number_in(const toml::table& t, const char* key, double def, double lo, double hi,
                   const std::string& ctx) const {
    const toml::node* n = t.get(key);
    if (!n) return def;
    const double v = number(*n, ctx + key);
    if (!(v >= lo && v <= hi))
      fail(n, ctx + key + " = " + text(v) + " outside [" + text(lo) + ", " + text(hi) + "]");
    return v;
  }

  int int_in(const toml::table& t, const char* key, int def, int lo, int hi, const std::string& ctx) const {
    const toml::node* n = t.get(key);
    if (!n) return def;
    const auto v = n->value<std::int64_t>();
    if (!v || !n->is_integer()) fail(n, ctx + key + " must be an integer");
    if (*v < lo || *v > hi) fail(n, ctx + key + " = " + std::to_string(*v) + " outside [" + std::to_string(lo) + ", " +
                                         std::to_string(hi) + "]");
    return int(*v);
  }

  std::string string_of(const toml::table& t, const char* key, const std::string& def,
                        const std::set<std::string>& allowed, const std::string& ctx) const {
    const toml::node* n = t.get(key);
    if (!n) return def;
    const auto v = n->value<std::string>();
    if (!v) fail(n, ctx + key + " must be a string");
    if (!allowed.empty() && !allowed.count(*v)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : "|") + a;
      fail(n, ctx + key + " = '" + *v + "' is not " + list);
    }
    return *v;
  }

  std::vector<double> numbers(const toml::node* n, const std::string& key) const {
    std::vector<double> out;
    if (!n) return out;
    const toml::array* a = n->as_array();
    if (!a) fail(n, key + " must be an array");
    for (const auto& e : *a) out.push_back(number(e, key));
    return out;
  }

  std::vector<std::int64_t> integers(const toml::node* n, const std::string& key, std::vector<std::int64_t> def) const {
    if (!n) return def;
    std::vector<std::int64_t> out;
    for (double v : numbers(n, key)) {
      if (v < 0 || v > 9e18 || v != std::floor(v)) fail(n, key + ": seeds are integers in [0, 9e+18]");
      out.push_back(std::int64_t(v));
    }
    return out;
  }

  const toml::table& table_or_empty(const toml::table& root, const char* key) const {
    static const toml::table empty;
    const toml::node* n = root.get(key);
    if (!n) return empty;
    if (!n->as_table()) fail(n, std::string("[") + key + "] must be a table");
    return *n->as_table();
  }

  std::string path_of(const toml::table& root, const char* key) const {
    const auto v = root[key].value<std::string>();
    if (!v) fail(root.get(key), std::string("missing key '") + key + "' (a path relative to this file)");
    fs::path p(*v);
    if (p.is_relative()) p = fs::absolute(fs::path(file)).parent_path() / p;
    p = p.lexically_normal();
    std::error_code ec;  // a name too long for the filesystem is no file either, not a filesystem_error
    if (!fs::is_regular_file(p, ec)) fail(root.get(key), std::string(key) + ": no file " + p.string());
    return p.string();
  }
};

CalParameter parse_parameter(const Reader& r, const toml::table& t, const std::string& ctx) {
  r.check_keys(t, {"key", "range", "log"}, ctx);
  CalParameter p;
  p.key = r.string_of(t, "key", "", {}, ctx + ".");
  if (p.key.find('.') == std::string::npos) r.fail(&t, ctx + ".key must be a dotted case key, e.g. contact.ced_j_m3");
  const auto range = r.numbers(t.get("range"), ctx + ".range");
  if (range.size() != 2) r.fail(t.get("range") ? t.get("range") : &t, ctx + ".range must be [lo, hi]");
  p.lo = range[0];
  p.hi = range[1];
  if (const toml::node* n = t.get("log")) {
    if (!n->is_boolean()) r.fail(n, ctx + ".log must be true or false");
    p.log = *n->value<bool>();
  }
  if (!(p.hi > p.lo)) r.fail(t.get("range"), ctx + ".range needs hi > lo");
  if (p.log && !(p.lo > 0)) r.fail(t.get("range"), ctx + ".range needs lo > 0 with log = true");
  return p;
}

void parse_field(const Reader& r, const toml::table& root, CalibrationConfig& c) {
  const toml::array* ps = root["parameter"].as_array();
  if (!ps || ps->empty()) r.fail(root.get("parameter"), "no [[parameter]] tables (at least one case key with a range)");
  std::set<std::string> keys;
  for (size_t i = 0; i < ps->size(); ++i) {
    const std::string ctx = "parameter[" + std::to_string(i) + "]";
    const toml::table* t = (*ps)[i].as_table();
    if (!t) r.fail(&(*ps)[i], ctx + " must be a table");
    c.params.push_back(parse_parameter(r, *t, ctx));
    if (!keys.insert(c.params.back().key).second) r.fail(t, ctx + ": key '" + c.params.back().key + "' given twice");
  }
  if (c.dim() > 10) r.fail(ps, "at most 10 parameters");
  if (const toml::array* ts = root["tie"].as_array()) {
    for (size_t i = 0; i < ts->size(); ++i) {
      const std::string ctx = "tie[" + std::to_string(i) + "]";
      const toml::table* t = (*ts)[i].as_table();
      if (!t) r.fail(&(*ts)[i], ctx + " must be a table");
      r.check_keys(*t, {"key", "same_as"}, ctx);
      CalTie tie{r.string_of(*t, "key", "", {}, ctx + "."), r.string_of(*t, "same_as", "", {}, ctx + ".")};
      if (tie.key.empty() || keys.count(tie.key)) r.fail(t, ctx + ".key must be a case key that is not a parameter");
      if (!keys.count(tie.same_as)) r.fail(t, ctx + ".same_as '" + tie.same_as + "' is not a parameter key");
      c.ties.push_back(tie);
      keys.insert(tie.key);
    }
  }
  if (const toml::node* f = root.get("fixed")) {
    if (!f->as_table()) r.fail(f, "[fixed] must be a table of case keys");
    for (const auto& [k, v] : *f->as_table()) {
      const std::string key(k.str());
      if (keys.count(key)) r.fail(&v, "fixed." + key + " is also a parameter or tie");
      if (auto d = v.value<double>(); d && (v.is_number())) c.fixed[key] = value_text(*d);
      else if (auto s = v.value<std::string>()) c.fixed[key] = *s;
      else if (auto b = v.value<bool>()) c.fixed[key] = *b ? "true" : "false";
      else r.fail(&v, "fixed." + key + " must be a number, string or boolean");
    }
  }
}

void parse_observables(const Reader& r, const toml::table& root, CalibrationConfig& c) {
  const toml::table& t = r.table_or_empty(root, "observables");
  r.check_keys(t, {"use", "arching", "arching_sd", "openings"}, "observables");
  c.observables.assign(std::begin(kObservables), std::end(kObservables));
  if (const toml::node* n = t.get("use")) {
    const toml::array* a = n->as_array();
    if (!a) r.fail(n, "observables.use must be an array of names");
    c.observables.clear();
    for (const auto& e : *a) {
      const auto s = e.value<std::string>();
      bool found = false;
      for (Observable o : kObservables)
        if (s && *s == key_of(o)) c.observables.push_back(o), found = true;
      if (!found) r.fail(&e, "observables.use: not one of mass_loss_kg|shear_angle_deg|aor_deg|flow_rate_kg_s");
    }
  }
  if (const toml::node* n = t.get("arching")) {
    if (!n->is_boolean()) r.fail(n, "observables.arching must be true or false");
    c.arching = *n->value<bool>();
  }
  c.arching_sd = r.number_in(t, "arching_sd", c.arching_sd, 0.01, 1.0, "observables.");
  c.openings = r.numbers(t.get("openings"), "observables.openings");
}

void parse_plan(const Reader& r, const toml::table& root, CalibrationConfig& c) {
  const toml::table& w = r.table_or_empty(root, "waves");
  r.check_keys(w, {"first_points", "points", "max", "design"}, "waves");
  c.first_points = r.int_in(w, "first_points", c.first_points, 2, 100000, "waves.");
  c.points = r.int_in(w, "points", c.points, 1, 100000, "waves.");
  c.max_waves = r.int_in(w, "max", c.max_waves, 1, 100, "waves.");
  c.design = r.string_of(w, "design", c.design, {"lhs", "sobol"}, "waves.");
  const toml::table& rep = r.table_or_empty(root, "replicates");
  r.check_keys(rep, {"points", "later_points", "seeds", "seed_key"}, "replicates");
  c.replicate_points = r.int_in(rep, "points", c.replicate_points, 0, c.first_points, "replicates.");
  c.replicate_later_points = r.int_in(rep, "later_points", c.replicate_later_points, 0, c.points, "replicates.");
  c.replicate_seeds = r.integers(rep.get("seeds"), "replicates.seeds", c.replicate_seeds);
  c.seed_key = r.string_of(rep, "seed_key", c.seed_key, {}, "replicates.");
  if (c.replicate_points > 0 && c.replicate_seeds.empty())
    r.fail(rep.get("seeds"), "replicates.seeds is empty but replicates.points > 0");
  const toml::table& co = r.table_or_empty(root, "confirm");
  r.check_keys(co, {"seeds"}, "confirm");
  c.confirm_seeds = r.integers(co.get("seeds"), "confirm.seeds", c.confirm_seeds);
}

void parse_model(const Reader& r, const toml::table& root, CalibrationConfig& c) {
  const toml::table& im = r.table_or_empty(root, "implausibility");
  r.check_keys(im, {"cutoff", "combine", "band_sigmas", "model_rel"}, "implausibility");
  c.cutoff = r.number_in(im, "cutoff", c.cutoff, 0.5, 10, "implausibility.");
  c.combine = r.string_of(im, "combine", "max", {"max", "second_max"}, "implausibility.") == "max" ? Combine::max
                                                                                                  : Combine::second_max;
  c.band_sigmas = r.number_in(im, "band_sigmas", c.cutoff, 0.5, 10, "implausibility.");
  c.model_rel = r.number_in(im, "model_rel", c.model_rel, 0, 10, "implausibility.");
  const toml::table& st = r.table_or_empty(root, "stop");
  r.check_keys(st, {"runs", "volume_change", "emulator_variance_ratio"}, "stop");
  c.budget_runs = r.int_in(st, "runs", c.budget_runs, 1, 10000000, "stop.");
  c.stop_volume_change = r.number_in(st, "volume_change", c.stop_volume_change, 0, 1, "stop.");
  c.stop_variance_ratio = r.number_in(st, "emulator_variance_ratio", c.stop_variance_ratio, 0, 100, "stop.");
  const toml::table& em = r.table_or_empty(root, "emulator");
  r.check_keys(em, {"kernel", "mean", "restarts"}, "emulator");
  c.kernel = parse_gp_kernel(r.string_of(em, "kernel", "matern52", {"matern52", "sqexp"}, "emulator."));
  c.mean = parse_gp_mean(r.string_of(em, "mean", "linear", {"constant", "linear"}, "emulator."));
  c.restarts = r.int_in(em, "restarts", c.restarts, 1, 100, "emulator.");
  const toml::table& sa = r.table_or_empty(root, "sampling");
  r.check_keys(sa, {"candidates", "max_batches", "posterior_samples", "credible"}, "sampling");
  c.candidates = r.int_in(sa, "candidates", c.candidates, 100, 10000000, "sampling.");
  c.max_batches = r.int_in(sa, "max_batches", c.max_batches, 1, 1000, "sampling.");
  c.posterior_samples = r.int_in(sa, "posterior_samples", c.posterior_samples, 10, 10000000, "sampling.");
  c.credible = r.number_in(sa, "credible", c.credible, 0.5, 0.999, "sampling.");
}

/// `set = { "key" = value, ... }` of a table: a value for every parameter, inside its range.
std::map<std::string, double> parameter_set(const Reader& r, const toml::table& t, const CalibrationConfig& c,
                                            const std::string& ctx) {
  const toml::table* set = t["set"].as_table();
  if (!set) r.fail(&t, ctx + ".set must be a table { \"case.key\" = value, ... } over the parameters");
  std::map<std::string, double> out;
  for (const auto& [k, v] : *set) out[std::string(k.str())] = r.number(v, ctx + ".set." + std::string(k.str()));
  for (const auto& p : c.params) {
    if (!out.count(p.key)) r.fail(&t, ctx + ".set lacks parameter " + p.key);
    const double v = out.at(p.key);
    if (!(v >= p.lo && v <= p.hi))
      r.fail(&t, ctx + ".set." + p.key + " = " + value_text(v) + " outside its range [" + Reader::text(p.lo) + ", " +
                     Reader::text(p.hi) + "]");
  }
  if (out.size() != c.params.size()) r.fail(&t, ctx + ".set has a key that is not a parameter");
  return out;
}

void parse_output(const Reader& r, const toml::table& root, CalibrationConfig& c) {
  const toml::table& an = r.table_or_empty(root, "angles");
  r.check_keys(an, {"band_width", "slice", "max_speed"}, "angles");
  c.angles.band_width_diameters = r.number_in(an, "band_width", c.angles.band_width_diameters, 0.05, 20, "angles.");
  c.angles.slice_thickness_diameters =
      r.number_in(an, "slice", c.angles.slice_thickness_diameters, 0.5, 100, "angles.");
  c.angles.max_speed_m_s = r.number_in(an, "max_speed", c.angles.max_speed_m_s, 0, 1e300, "angles.");
  const toml::table& rp = r.table_or_empty(root, "report");
  r.check_keys(rp, {"ced_slices", "raster"}, "report");
  c.ced_slices = r.numbers(rp.get("ced_slices"), "report.ced_slices");
  c.raster = r.int_in(rp, "raster", c.raster, 10, 1000, "report.");
  if (const toml::array* cs = root["check"].as_array()) {
    for (size_t i = 0; i < cs->size(); ++i) {
      const std::string ctx = "check[" + std::to_string(i) + "]";
      const toml::table* t = (*cs)[i].as_table();
      if (!t) r.fail(&(*cs)[i], ctx + " must be a table");
      r.check_keys(*t, {"name", "set"}, ctx);
      CalCheckPoint cp;
      cp.name = r.string_of(*t, "name", ctx, {}, ctx + ".");
      cp.set = parameter_set(r, *t, c, ctx);
      c.checks.push_back(cp);
    }
  }
  if (const toml::node* n = root.get("truth")) {
    if (!n->as_table()) r.fail(n, "[truth] must be a table with set = { ... } and seeds = [...]");
    r.check_keys(*n->as_table(), {"set", "seeds"}, "truth");
    c.truth.given = true;
    c.truth.set = parameter_set(r, *n->as_table(), c, "truth");
    c.truth.seeds = r.integers(n->as_table()->get("seeds"), "truth.seeds", c.truth.seeds);
    if (c.truth.seeds.empty()) r.fail(n, "truth.seeds is empty");
  }
}

/// Openings default to the measurement file's; each must be measured; at least one observable used.
void check_against_measurements(const Reader& r, CalibrationConfig& c, const Measurements& m) {
  if (c.openings.empty())
    for (const auto& om : m.openings) c.openings.push_back(om.slot_width_m);
  for (double w : c.openings) {
    bool found = false;
    for (const auto& om : m.openings) found |= std::abs(om.slot_width_m - w) < 1e-9;
    if (!found) r.fail(nullptr, "observables.openings: " + value_text(w) + " m is not an opening of " + m.source);
  }
  int used = 0;
  for (const auto& om : m.openings)
    for (const auto& t : om.targets)
      for (Observable o : c.observables) used += t.use && t.observable == o;
  if (used == 0 && !c.arching)
    r.fail(nullptr, "no observable to calibrate: none of observables.use is used in " + m.source + ", arching off");
}

}  // namespace

CalibrationConfig read_calibration(const std::string& path, const std::string& measurements_override) {
  Reader r{fs::absolute(path).lexically_normal().string()};
  const toml::table root = read_toml_file(r.file, "calibration file");
  r.check_keys(root, {"base_case", "measurements", "seed", "fixed", "parameter", "tie", "observables", "waves",
                      "replicates", "implausibility", "stop", "emulator", "sampling", "confirm", "angles", "report",
                      "check", "truth"}, "");
  CalibrationConfig c;
  c.source = r.file;
  c.base_case = r.path_of(root, "base_case");
  if (measurements_override.empty()) c.measurements_file = r.path_of(root, "measurements");
  else c.measurements_file = fs::absolute(measurements_override).lexically_normal().string();
  c.seed = std::uint64_t(r.int_in(root, "seed", 1, 0, 2147483647, ""));
  parse_field(r, root, c);
  parse_observables(r, root, c);
  parse_plan(r, root, c);
  for (const std::string& reserved : {std::string("apparatus.slot_width_m"), c.seed_key}) {
    bool clash = c.fixed.count(reserved) > 0;
    for (const auto& p : c.params) clash |= p.key == reserved;
    for (const auto& t : c.ties) clash |= t.key == reserved;
    if (clash) r.fail(nullptr, reserved + " is set by dem-calibrate itself (openings, replicate seeds); "
                                          "it cannot be a parameter, tie or fixed key");
  }
  parse_model(r, root, c);
  parse_output(r, root, c);
  const Measurements m = read_measurements(c.measurements_file);
  check_against_measurements(r, c, m);
  const int first = c.wave_runs(c.first_points, c.replicate_points);
  if (first + c.confirm_runs() > c.budget_runs)
    r.fail(nullptr, "stop.runs = " + std::to_string(c.budget_runs) + " is less than wave 1 (" + std::to_string(first) +
                        " runs) plus the confirmation runs (" + std::to_string(c.confirm_runs()) + ")");
  return c;
}

}  // namespace dd::calib
