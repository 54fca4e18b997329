// The base sweep of the discrepancy loop (one dem-sweep folder, or several merged into one design) and the base
// surrogate of each datum: a multilinear surface on a full grid, or a GP emulator over any design.
// docs/diagnose.md "Inputs" and "Method" 1.
#include "calib/diagnose/base_surrogate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <set>

#include "calib/errors.hpp"
#include "calib/surface/iso.hpp"
#include "calib/sweep/manifest.hpp"

namespace dd::calib {

namespace fs = std::filesystem;

const char* to_string(SurrogateKind k) { return k == SurrogateKind::gp ? "gp" : "grid"; }

bool same_opening(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(a)); }

double value_of(const RunRecord& r, Observable o) {
  if (r.status != RunStatus::ok) return std::numeric_limits<double>::quiet_NaN();
  return observable_value(r, o);
}

double mean_finite(const std::vector<double>& v, size_t* n) {
  double s = 0;
  size_t k = 0;
  for (double x : v)
    if (std::isfinite(x)) { s += x; ++k; }
  if (n) *n = k;
  return k ? s / k : std::numeric_limits<double>::quiet_NaN();
}

double to_number(const std::string& s, const std::string& file, const std::string& key) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0') throw InputError(file, "value '" + s + "' of '" + key + "' is not a number");
  return v;
}

namespace {

constexpr const char* kSlotKey = "apparatus.slot_width_m";
constexpr const char* kSeedKey = "run.seed";

std::string joined(const std::vector<std::string>& v, const char* sep = ", ") {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

/// One dem-sweep folder, or several merged: the runs and each manifest key's value text per run ("" where a run
/// lacks the key), with the manifest each run comes from.
struct Folder {
  std::vector<std::string> keys;
  std::vector<RunRecord> records;
  std::map<std::string, std::vector<std::string>> col;
  std::vector<std::string> manifest;  ///< per run
};

Folder read_folder(const std::string& dir) {
  const Manifest m = read_manifest(dir);
  const std::string csv = (fs::path(dir) / "results.csv").string();
  if (!fs::exists(csv)) throw InputError(csv, "no results table (run `dem-sweep collect " + dir + "` first)");
  const auto rows = read_results_csv(csv);
  std::map<std::string, const RunRecord*> by_id;
  for (const auto& r : rows) by_id[r.run_id] = &r;
  Folder f;
  f.keys = m.keys;
  for (const auto& row : m.rows) {
    auto it = by_id.find(row.run_id);
    if (it == by_id.end()) throw InputError(csv, "run " + row.run_id + " of the manifest is missing");
    f.records.push_back(*it->second);
    for (const auto& k : m.keys) f.col[k].push_back(row.set.count(k) ? row.set.at(k) : "");
    f.manifest.push_back(dir + "/manifest.csv");
  }
  if (!f.col.count(kSlotKey))
    throw InputError(dir + "/manifest.csv", std::string("the sweep does not vary ") + kSlotKey);
  return f;
}

/// What each key is, besides the opening and run.seed: fixed (one value in every run), tied (equal in every run to
/// an earlier varying key, as AED = CED) or varying (a parameter of the fit).
struct Roles {
  std::vector<std::string> varying;
  std::map<std::string, std::string> tied, fixed;
};

Roles roles_of(const Folder& f) {
  Roles r;
  for (const auto& k : f.keys) {
    if (k == kSlotKey || k == kSeedKey) continue;
    const auto& c = f.col.at(k);
    std::set<std::string> vals(c.begin(), c.end());
    if (vals.size() == 1) { r.fixed[k] = *vals.begin(); continue; }
    std::string tie;
    for (const auto& j : r.varying)
      if (f.col.at(j) == c) { tie = j; break; }
    if (!tie.empty()) { r.tied[k] = tie; continue; }
    r.varying.push_back(k);
  }
  return r;
}

std::string roles_text(const Roles& r) {
  std::vector<std::string> ties;
  for (const auto& [k, src] : r.tied) ties.push_back(k + " = " + src);
  return "varies " + (r.varying.empty() ? std::string("nothing") : joined(r.varying)) +
         (ties.empty() ? "" : "; ties " + joined(ties));
}

/// Why folder `f` cannot join the design of `ref` (empty: it can). The case keys besides the opening and run.seed
/// must be the same; a folder that varies keys must vary ref's with ref's ties; every run must keep ref's ties and
/// fixed values (so a folder of one point, a calibration's confirmation runs, joins when it agrees with them).
std::string mismatch(const Folder& ref, const Roles& rr, const Folder& f, const Roles& fr) {
  auto model_keys = [](const Folder& x) {
    std::vector<std::string> v;
    for (const auto& k : x.keys)
      if (k != kSlotKey && k != kSeedKey) v.push_back(k);
    return v;
  };
  if (model_keys(f) != model_keys(ref))
    return "it sets the case keys " + joined(model_keys(f)) + ", the other " + joined(model_keys(ref));
  if (!fr.varying.empty() && (fr.varying != rr.varying || fr.tied != rr.tied))
    return "it " + roles_text(fr) + ", the other " + roles_text(rr);
  for (const auto& [k, v] : rr.fixed)
    for (const auto& s : f.col.at(k))
      if (s != v) return "it sets " + k + " = " + s + ", the other fixes it at " + v;
  for (const auto& [k, src] : rr.tied)
    if (f.col.at(k) != f.col.at(src)) return "its runs break the tie " + k + " = " + src + " of the other";
  return "";
}

/// The folders as one: the runs in order, the keys of the first folder and then any other (run.seed).
Folder merged(const std::vector<Folder>& fs) {
  if (fs.size() == 1) return fs.front();
  Folder all;
  for (const auto& f : fs)
    for (const auto& k : f.keys)
      if (std::find(all.keys.begin(), all.keys.end(), k) == all.keys.end()) all.keys.push_back(k);
  for (const auto& f : fs) {
    all.records.insert(all.records.end(), f.records.begin(), f.records.end());
    all.manifest.insert(all.manifest.end(), f.manifest.begin(), f.manifest.end());
    for (const auto& k : all.keys) {
      auto& c = all.col[k];
      const auto it = f.col.find(k);
      if (it != f.col.end()) c.insert(c.end(), it->second.begin(), it->second.end());
      else c.resize(c.size() + f.records.size());
    }
  }
  return all;
}

/// The folders read, checked against the first that varies a key, and merged.
Folder read_folders(const std::vector<std::string>& dirs) {
  std::vector<Folder> fs;
  std::vector<Roles> roles;
  for (const auto& d : dirs) {
    fs.push_back(read_folder(d));
    roles.push_back(roles_of(fs.back()));
  }
  size_t ref = 0;
  while (ref + 1 < fs.size() && roles[ref].varying.empty()) ++ref;
  for (size_t i = 0; i < fs.size(); ++i) {
    if (i == ref) continue;
    const std::string why = mismatch(fs[ref], roles[ref], fs[i], roles[i]);
    if (!why.empty())
      throw InputError(dirs[i], "cannot be merged with the base sweep " + dirs[ref] + " into one design: " + why);
  }
  return merged(fs);
}

/// Grid: distinct run.seed values. Gp: the fewest runs at one point (the same keys but run.seed) of an opening.
int seeds_per_node(const Folder& f, SurrogateKind kind) {
  if (kind == SurrogateKind::grid) {
    if (!f.col.count(kSeedKey)) return 1;
    const std::set<std::string> seeds(f.col.at(kSeedKey).begin(), f.col.at(kSeedKey).end());
    return static_cast<int>(seeds.size());
  }
  std::map<std::string, int> runs_at;
  for (size_t r = 0; r < f.records.size(); ++r) {
    std::string point;
    for (const auto& k : f.keys)
      if (k != kSeedKey) point += k + "=" + f.col.at(k)[r] + "\n";
    ++runs_at[point];
  }
  int fewest = std::numeric_limits<int>::max();
  for (const auto& [p, n] : runs_at) fewest = std::min(fewest, n);
  return runs_at.empty() ? 1 : fewest;
}

/// Kind grid: every opening has a run at every node of the axes.
void check_full_grid(const BaseSweep& b, const std::vector<double>& slot_of_run) {
  size_t nodes = 1;
  std::vector<std::string> dims;
  for (size_t k = 0; k < b.keys.size(); ++k) {
    nodes *= b.axes[k].size();
    dims.push_back(std::to_string(b.axes[k].size()) + " values of " + b.keys[k]);
  }
  for (double slot : b.openings) {
    std::set<std::vector<double>> points;
    for (size_t r = 0; r < b.records.size(); ++r) {
      if (!same_opening(slot_of_run[r], slot)) continue;
      std::vector<double> p;
      for (const auto& k : b.keys) p.push_back(b.params[r].at(k));
      points.insert(p);
    }
    if (points.size() < nodes)
      throw InputError(b.dirs.front() + "/manifest.csv",
                       "the base sweep is not a full grid: at opening " + value_text(slot) + " m it has runs at " +
                           std::to_string(points.size()) + " of the " + std::to_string(nodes) + " nodes (" +
                           joined(dims, " x ") + "); [surrogate] kind = \"gp\" in the diagnosis file fits a design "
                           "that is not a grid");
  }
}

}  // namespace

BaseSweep read_base_sweep(const std::vector<std::string>& dirs, SurrogateKind kind) {
  if (dirs.empty()) throw InputError("", "no base sweep folder");
  if (kind == SurrogateKind::grid && dirs.size() > 1)
    throw InputError(dirs[1], "several base sweep folders (" + joined(dirs) + ") merge into a design that is not a "
                              "grid: set [surrogate] kind = \"gp\" in the diagnosis file (kind \"grid\" takes one)");
  const Folder f = read_folders(dirs);
  BaseSweep b;
  b.dirs = dirs;
  b.records = f.records;
  b.seeds_per_node = seeds_per_node(f, kind);
  const Roles roles = roles_of(f);
  b.fixed = roles.fixed;
  b.tied = roles.tied;
  b.keys = roles.varying;
  if (b.keys.empty()) throw InputError(dirs.front() + "/manifest.csv", "the base sweep varies no model parameter");
  for (const auto& k : b.keys) {
    std::set<double> vals;
    for (size_t r = 0; r < f.records.size(); ++r) vals.insert(to_number(f.col.at(k)[r], f.manifest[r], k));
    b.axes.emplace_back(vals.begin(), vals.end());
  }
  std::set<double> ops;
  std::vector<double> slot_of_run;
  for (size_t r = 0; r < b.records.size(); ++r) {
    std::map<std::string, double> p;
    for (const auto& k : b.keys) p[k] = to_number(f.col.at(k)[r], f.manifest[r], k);
    b.params.push_back(p);
    slot_of_run.push_back(to_number(f.col.at(kSlotKey)[r], f.manifest[r], kSlotKey));
    ops.insert(slot_of_run.back());
  }
  b.openings.assign(ops.begin(), ops.end());
  if (kind == SurrogateKind::grid) check_full_grid(b, slot_of_run);
  return b;
}

void check_log_keys(const BaseSweep& b, const SurrogateOptions& so, const std::string& config_file) {
  for (const auto& key : so.log_keys) {
    const auto it = std::find(b.keys.begin(), b.keys.end(), key);
    const std::string head = "surrogate.log_keys: '" + key + "' ";
    if (it == b.keys.end()) {
      const std::string role = b.tied.count(key)    ? "; it is tied to " + b.tied.at(key)
                               : b.fixed.count(key) ? "; it is fixed at " + b.fixed.at(key)
                                                    : "";
      throw InputError(config_file, head + "is not a key the base design of " + joined(b.dirs) + " varies" + role +
                                        " (allowed: " + joined(b.keys) + ")");
    }
    const double lo = b.axes[static_cast<size_t>(it - b.keys.begin())].front();
    if (!(lo > 0))
      throw InputError(config_file, head + "takes the value " + value_text(lo) + " in the base design of " +
                                        joined(b.dirs) + " (allowed: keys whose values are all > 0)");
  }
}

namespace {

/// Multilinear interpolation on a tensor grid (last axis fastest), clamped to the grid's box.
struct GridSurface final : DatumSurface {
  std::vector<std::vector<double>> axes;
  std::vector<double> v;
  double eval(const std::vector<double>& x) const override {
    const size_t d = axes.size();
    std::vector<size_t> i0(d);
    std::vector<double> t(d);
    for (size_t k = 0; k < d; ++k) {
      const auto& a = axes[k];
      if (a.size() == 1) { i0[k] = 0; t[k] = 0; continue; }
      const double xc = std::clamp(x[k], a.front(), a.back());
      size_t j = static_cast<size_t>(std::upper_bound(a.begin(), a.end(), xc) - a.begin());
      j = std::clamp<size_t>(j, 1, a.size() - 1) - 1;
      i0[k] = j;
      t[k] = (xc - a[j]) / (a[j + 1] - a[j]);
    }
    double s = 0;
    for (size_t corner = 0; corner < (size_t{1} << d); ++corner) {
      double w = 1;
      size_t idx = 0;
      for (size_t k = 0; k < d; ++k) {
        const bool up = (corner >> k) & 1;
        if (up && axes[k].size() == 1) { w = 0; break; }
        w *= up ? t[k] : 1 - t[k];
        idx = idx * axes[k].size() + i0[k] + (up ? 1 : 0);
      }
      if (w != 0) s += w * v[idx];
    }
    return s;
  }
};

/// Grid surface of one observable at one opening; nullptr with `why` when a node has no finite ok value.
std::unique_ptr<DatumSurface> grid_for(const BaseSweep& b, double slot, Observable o, std::string& why) {
  auto g = std::make_unique<GridSurface>();
  g->axes = b.axes;
  size_t total = 1;
  for (const auto& a : b.axes) total *= a.size();
  std::vector<std::vector<double>> node(total);
  for (size_t r = 0; r < b.records.size(); ++r) {
    if (!same_opening(b.records[r].slot_width_m, slot)) continue;
    size_t idx = 0;
    for (size_t k = 0; k < b.keys.size(); ++k) {
      const auto& a = b.axes[k];
      const size_t i = static_cast<size_t>(std::lower_bound(a.begin(), a.end(), b.params[r].at(b.keys[k])) - a.begin());
      idx = idx * a.size() + i;
    }
    node[idx].push_back(value_of(b.records[r], o));
  }
  g->v.resize(total);
  for (size_t i = 0; i < total; ++i) {
    size_t n = 0;
    g->v[i] = mean_finite(node[i], &n);
    if (n == 0) {
      why = node[i].empty() ? "the base sweep is not a full grid at this opening"
                            : "a base-sweep node has no ok run with a finite value";
      return nullptr;
    }
  }
  return g;
}

/// The map of base-key values to the unit cube: u = (v - lo) / (hi - lo), v = x or (log keys) log10 x, with lo
/// and hi the ends of each key's axis in the same units.
struct UnitScale {
  std::vector<double> lo, hi;
  std::vector<bool> log;
  Eigen::VectorXd operator()(const std::vector<double>& x) const {
    Eigen::VectorXd u(static_cast<Eigen::Index>(lo.size()));  // x may carry more (a candidate's strength)
    for (size_t k = 0; k < lo.size(); ++k) {
      const double v = log[k] ? std::log10(x[k]) : x[k];
      u(static_cast<Eigen::Index>(k)) = (v - lo[k]) / (hi[k] - lo[k]);
    }
    return u;
  }
};

UnitScale unit_scale(const BaseSweep& b, const SurrogateOptions& so) {
  UnitScale s;
  for (size_t k = 0; k < b.keys.size(); ++k) {
    const bool lg = std::find(so.log_keys.begin(), so.log_keys.end(), b.keys[k]) != so.log_keys.end();
    s.log.push_back(lg);
    s.lo.push_back(lg ? std::log10(b.axes[k].front()) : b.axes[k].front());
    s.hi.push_back(lg ? std::log10(b.axes[k].back()) : b.axes[k].back());
  }
  return s;
}

/// The mean of a GP's latent response over the unit cube of UnitScale.
class GpSurface final : public DatumSurface {
 public:
  GpSurface(Gp gp, UnitScale scale) : gp_(std::move(gp)), scale_(std::move(scale)) {}
  double eval(const std::vector<double>& x) const override { return gp_.predict_mean(scale_(x)); }

 private:
  Gp gp_;
  UnitScale scale_;
};

/// GP of one observable at one opening, fitted to every ok run with a finite value there (replicates included: the
/// nugget takes the seed scatter); nullptr with `why` below 2 d + 2 such runs or when the fit fails.
std::unique_ptr<DatumSurface> gp_for(const BaseSweep& b, double slot, Observable o, const SurrogateOptions& so,
                                     std::string& why, SurrogateLoo* loo) {
  const size_t d = b.keys.size();
  UnitScale scale = unit_scale(b, so);
  std::vector<Eigen::VectorXd> us;
  std::vector<double> ys;
  for (size_t r = 0; r < b.records.size(); ++r) {
    const double y = same_opening(b.records[r].slot_width_m, slot) ? value_of(b.records[r], o) : NAN;
    if (!std::isfinite(y)) continue;
    std::vector<double> x;
    for (const auto& k : b.keys) x.push_back(b.params[r].at(k));
    us.push_back(scale(x));
    ys.push_back(y);
  }
  const size_t need = 2 * d + 2;
  if (ys.size() < need) {
    why = "the GP surrogate needs " + std::to_string(need) + " ok runs with a finite value at this opening (2 d + 2), "
          "the base sweep has " + std::to_string(ys.size());
    return nullptr;
  }
  const auto n = static_cast<Eigen::Index>(ys.size());
  Eigen::MatrixXd X(n, static_cast<Eigen::Index>(d));
  Eigen::VectorXd y(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    X.row(i) = us[static_cast<size_t>(i)].transpose();
    y(i) = ys[static_cast<size_t>(i)];
  }
  GpFitOptions fo;
  fo.kernel = so.kernel;
  fo.mean = so.mean;
  Gp gp;
  try {
    gp = Gp::fit_ml(X, y, fo);
  } catch (const std::exception& e) {  // InputError or RunError of the GP: this datum only
    why = std::string("the GP surrogate could not be fitted (") + e.what() + ")";
    return nullptr;
  }
  if (loo) {
    const GpLoo l = gp.loo();
    double s = 0, within = 0;
    for (double z : l.z) {
      s += z * z;
      within += std::abs(z) <= 2 ? 1 : 0;
    }
    loo->runs = static_cast<int>(n);
    loo->rms_z = std::sqrt(s / static_cast<double>(n));
    loo->within_2 = within / static_cast<double>(n);
  }
  return std::make_unique<GpSurface>(std::move(gp), std::move(scale));
}

}  // namespace

std::unique_ptr<DatumSurface> datum_surface(const BaseSweep& b, double slot, Observable o,
                                            const SurrogateOptions& so, std::string& why, SurrogateLoo* loo) {
  if (so.kind == SurrogateKind::grid) return grid_for(b, slot, o, why);
  return gp_for(b, slot, o, so, why, loo);
}

}  // namespace dd::calib
