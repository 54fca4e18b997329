#include "calib/sweep/design.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <toml++/toml.h>

#include "calib/errors.hpp"
#include "calib/sweep/sampling.hpp"
#include "calib/table/toml_file.hpp"

namespace dd::calib {

std::uint64_t fnv1a64(const std::string& s) {
  std::uint64_t h = 14695981039346656037ull;  // FNV offset basis
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;  // FNV prime
  }
  return h;
}

std::string run_id_of(const Assignment& a) {
  std::string text;
  for (const auto& [k, v] : a) text += k + "=" + v + "\n";
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(fnv1a64(text)));
  return buf;
}

std::string value_text(double v) {
  char buf[32];
  for (int prec = 1; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

namespace {

double num(const toml::node& n, const std::string& file, const std::string& key) {
  if (auto v = n.value<double>()) return *v;
  throw InputError(file, "key '" + key + "' must be a number");
}

Axis parse_axis(const toml::table& t, const std::string& file, const std::string& ctx) {
  Axis a;
  const auto key = t["key"].value<std::string>();
  if (!key || key->empty()) throw InputError(file, ctx + ".key missing (a dotted case key)");
  a.key = *key;
  if (const toml::array* vals = t["values"].as_array()) {
    for (size_t i = 0; i < vals->size(); ++i) a.values.push_back(num((*vals)[i], file, ctx + ".values"));
    if (a.values.empty()) throw InputError(file, ctx + ".values is empty");
  } else if (const toml::array* r = t["range"].as_array()) {
    if (r->size() != 2) throw InputError(file, ctx + ".range must be [lo, hi]");
    a.is_range = true;
    a.lo = num((*r)[0], file, ctx + ".range");
    a.hi = num((*r)[1], file, ctx + ".range");
    a.log = t["log"].value_or(false);
    if (!(a.hi > a.lo) || (a.log && a.lo <= 0)) throw InputError(file, ctx + ".range needs hi > lo (> 0 for log)");
  } else if (auto same = t["same_as"].value<std::string>()) {
    a.same_as = *same;
  } else {
    throw InputError(file, ctx + " (" + a.key + ") needs values = [...], range = [lo, hi] or same_as = \"key\"");
  }
  return a;
}

}  // namespace

Design read_design(const std::string& path) {
  const toml::table root = read_toml_file(path, "design file");
  Design d;
  d.source = path;
  const auto base = root["base_case"].value<std::string>();
  if (!base) throw InputError(path, "missing key 'base_case'");
  namespace fs = std::filesystem;
  fs::path bp(*base);
  if (bp.is_relative()) bp = fs::absolute(fs::path(path)).parent_path() / bp;
  d.base_case = bp.lexically_normal().string();
  d.seed = static_cast<std::uint64_t>(root["seed"].value_or(int64_t{1}));
  if (const toml::table* s = root["sampling"].as_table()) {
    d.sampling = (*s)["method"].value_or(std::string("lhs"));
    d.count = static_cast<int>((*s)["count"].value_or(int64_t{0}));
    if (d.sampling != "lhs" && d.sampling != "sobol")
      throw InputError(path, "sampling.method '" + d.sampling + "' is not lhs|sobol");
  }
  if (const toml::table* o = root["openings"].as_table()) {
    Axis a = parse_axis(*o, path, "openings");
    d.axes.push_back(a);
  } else if (const toml::array* o = root["openings"].as_array()) {
    Axis a;
    a.key = "apparatus.slot_width_m";
    for (size_t i = 0; i < o->size(); ++i) a.values.push_back(num((*o)[i], path, "openings"));
    d.axes.push_back(a);
  }
  if (const toml::array* axes = root["axis"].as_array()) {
    for (size_t i = 0; i < axes->size(); ++i) {
      const toml::table* t = (*axes)[i].as_table();
      const std::string ctx = "axis[" + std::to_string(i) + "]";
      if (!t) throw InputError(path, ctx + " must be a table");
      d.axes.push_back(parse_axis(*t, path, ctx));
    }
  }
  if (d.axes.empty()) throw InputError(path, "no [[axis]] and no openings");
  std::set<std::string> keys;
  bool any_range = false;
  for (const auto& a : d.axes) {
    if (!keys.insert(a.key).second) throw InputError(path, "axis key '" + a.key + "' given twice");
    any_range |= a.is_range;
  }
  for (const auto& a : d.axes)
    if (!a.same_as.empty() && !keys.count(a.same_as))
      throw InputError(path, "axis '" + a.key + "': same_as '" + a.same_as + "' is not an axis key");
  if (any_range && d.count <= 0) throw InputError(path, "range axes need [sampling] count > 0");
  return d;
}

std::vector<PlannedRun> expand(const Design& d) {
  std::vector<const Axis*> grid, range, tied;
  for (const auto& a : d.axes) (a.is_range ? range : !a.same_as.empty() ? tied : grid).push_back(&a);
  std::vector<std::vector<double>> samples(1);
  if (!range.empty()) {
    const int dim = static_cast<int>(range.size());
    samples = d.sampling == "sobol" ? sobol(d.count, dim, d.seed) : latin_hypercube(d.count, dim, d.seed);
  }
  size_t n_grid = 1;
  for (const Axis* a : grid) n_grid *= a->values.size();
  std::vector<PlannedRun> out;
  for (size_t g = 0; g < n_grid; ++g) {
    Assignment base;
    size_t rest = g;
    for (size_t k = grid.size(); k-- > 0;) {  // last grid axis varies fastest
      base[grid[k]->key] = value_text(grid[k]->values[rest % grid[k]->values.size()]);
      rest /= grid[k]->values.size();
    }
    for (const auto& s : samples) {
      Assignment a = base;
      for (size_t k = 0; k < range.size(); ++k) {
        const Axis& ax = *range[k];
        const double v = ax.log ? std::exp(std::log(ax.lo) + s[k] * (std::log(ax.hi) - std::log(ax.lo)))
                                : ax.lo + s[k] * (ax.hi - ax.lo);
        a[ax.key] = value_text(v);
      }
      for (const Axis* t : tied) a[t->key] = a.at(t->same_as);
      out.push_back({run_id_of(a), a});
    }
  }
  return out;
}

}  // namespace dd::calib
