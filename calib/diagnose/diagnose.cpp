// The discrepancy loop: base fit, noise, candidate sweeps, leave-one-opening-out fits, confirmation, decision.
// Method and its assumptions: docs/diagnose.md.
#include "calib/diagnose/diagnose.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <limits>
#include <set>
#include <sstream>

#include "calib/errors.hpp"
#include "calib/surface/iso.hpp"
#include "calib/sweep/collect.hpp"
#include "calib/sweep/design.hpp"
#include "calib/sweep/manifest.hpp"
#include "calib/table/results_table.hpp"

namespace dd::calib {

namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr const char* kSlotKey = "apparatus.slot_width_m";
constexpr const char* kSeedKey = "run.seed";

std::string Datum::label() const { return std::string(key_of(observable)) + "@" + value_text(slot_width_m); }

namespace {

bool same_opening(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(a)); }

double to_number(const std::string& s, const std::string& file, const std::string& key) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0') throw InputError(file, "value '" + s + "' of '" + key + "' is not a number");
  return v;
}

/// Rounds to 4 significant digits: fitted points become readable run parameters.
double round4(double v) {
  if (v == 0 || !std::isfinite(v)) return v;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return std::strtod(buf, nullptr);
}

/// Multilinear interpolation on a tensor grid (last axis fastest), clamped to the grid's box.
struct GridSurface {
  std::vector<std::vector<double>> axes;
  std::vector<double> v;
  double eval(const std::vector<double>& x) const {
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

/// Deterministic box-constrained minimiser: a coarse grid, then repeated finer grids around the best point.
/// The objectives here are cheap (surrogates) and low-dimensional (2-4), and a grid cannot get lost.
std::vector<double> minimise(const std::function<double(const std::vector<double>&)>& f,
                             const std::vector<double>& lo, const std::vector<double>& hi) {
  const size_t d = lo.size();
  std::vector<double> best(d), a = lo, b = hi;
  double best_v = std::numeric_limits<double>::infinity();
  for (int level = 0; level < 8; ++level) {
    const int n = level == 0 ? (d <= 3 ? 21 : 13) : 7;
    size_t total = 1;
    for (size_t k = 0; k < d; ++k) total *= static_cast<size_t>(n);
    std::vector<double> x(d);
    for (size_t c = 0; c < total; ++c) {
      size_t rest = c;
      for (size_t k = d; k-- > 0;) {
        const int i = static_cast<int>(rest % n);
        rest /= n;
        x[k] = b[k] > a[k] ? a[k] + (b[k] - a[k]) * i / (n - 1) : a[k];
      }
      const double v = f(x);
      if (v < best_v) { best_v = v; best = x; }
    }
    for (size_t k = 0; k < d; ++k) {
      const double step = (b[k] - a[k]) / (n - 1);
      a[k] = std::max(lo[k], best[k] - 1.5 * step);
      b[k] = std::min(hi[k], best[k] + 1.5 * step);
    }
  }
  return best;
}

/// Runs a list of points through the sweep machinery (plan, resumable pool, collect) in `dir`.
std::vector<RunRecord> run_points(const std::string& dir, const std::string& base_case,
                                  const std::vector<Assignment>& points, const RunOptions& ro,
                                  const AngleOptions& ao, int& started, const std::string& stage) {
  std::vector<PlannedRun> runs;
  std::set<std::string> seen;
  std::vector<size_t> index_of(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const std::string id = run_id_of(points[i]);
    if (seen.insert(id).second) runs.push_back({id, points[i]});
    for (size_t k = 0; k < runs.size(); ++k)
      if (runs[k].run_id == id) index_of[i] = k;
  }
  const Manifest m = plan_rows(base_case, runs, dir, stage);
  if (ro.progress) std::fprintf(stderr, "dem-diagnose: %s: %zu runs in %s\n", stage.c_str(), runs.size(), dir.c_str());
  const SweepSummary s = run_sweep(m, ro);
  started += s.ok + s.unstable + s.failed;
  if (s.failed > 0)
    throw RunError(stage + ": " + std::to_string(s.failed) + " run(s) failed; see " + dir +
                   "/logs (rerun to resume; finished runs are kept)");
  const auto rows = collect_to_csv(m, ao);
  std::vector<RunRecord> out;
  for (size_t i = 0; i < points.size(); ++i) out.push_back(rows[index_of[i]]);
  return out;
}

double value_of(const RunRecord& r, Observable o) {
  if (r.status != RunStatus::ok) return kNaN;
  return observable_value(r, o);
}

double mean_finite(const std::vector<double>& v, size_t* n = nullptr) {
  double s = 0;
  size_t k = 0;
  for (double x : v)
    if (std::isfinite(x)) { s += x; ++k; }
  if (n) *n = k;
  return k ? s / k : kNaN;
}

double std_finite(const std::vector<double>& v) {
  size_t n = 0;
  const double m = mean_finite(v, &n);
  if (n < 2) return kNaN;
  double s = 0;
  for (double x : v)
    if (std::isfinite(x)) s += (x - m) * (x - m);
  return std::sqrt(s / (n - 1));
}

/// The base sweep: grid axes, ties, fixed keys, and one grid surface per datum.
struct BaseSweep {
  std::vector<std::string> keys;
  std::vector<std::vector<double>> axes;
  std::map<std::string, std::string> tied, fixed;
  std::vector<double> openings;
  std::vector<RunRecord> records;
  std::vector<std::map<std::string, double>> params;  ///< per record
  int seeds_per_node = 1;  ///< distinct run.seed values (each node has every seed)
};

BaseSweep read_base_sweep(const std::string& dir) {
  const Manifest m = read_manifest(dir);
  const std::string csv = (fs::path(dir) / "results.csv").string();
  if (!fs::exists(csv)) throw InputError(csv, "no results table (run `dem-sweep collect " + dir + "` first)");
  const auto rows = read_results_csv(csv);
  std::map<std::string, const RunRecord*> by_id;
  for (const auto& r : rows) by_id[r.run_id] = &r;
  BaseSweep b;
  std::map<std::string, std::vector<std::string>> col;
  for (const auto& row : m.rows) {
    auto it = by_id.find(row.run_id);
    if (it == by_id.end()) throw InputError(csv, "run " + row.run_id + " of the manifest is missing");
    b.records.push_back(*it->second);
    for (const auto& k : m.keys) col[k].push_back(row.set.count(k) ? row.set.at(k) : "");
  }
  if (!col.count(kSlotKey)) throw InputError(dir + "/manifest.csv", std::string("the sweep does not vary ") + kSlotKey);
  std::vector<std::string> varying;
  if (col.count(kSeedKey)) {
    const std::set<std::string> seeds(col[kSeedKey].begin(), col[kSeedKey].end());
    b.seeds_per_node = static_cast<int>(seeds.size());
  }
  for (const auto& k : m.keys) {
    if (k == kSlotKey || k == kSeedKey) continue;
    std::set<std::string> vals(col[k].begin(), col[k].end());
    if (vals.size() == 1) { b.fixed[k] = *vals.begin(); continue; }
    std::string tie;
    for (const auto& j : varying)
      if (col[j] == col[k]) { tie = j; break; }
    if (!tie.empty()) { b.tied[k] = tie; continue; }
    varying.push_back(k);
  }
  if (varying.empty()) throw InputError(dir + "/manifest.csv", "the base sweep varies no model parameter");
  b.keys = varying;
  for (const auto& k : b.keys) {
    std::set<double> vals;
    for (const auto& s : col[k]) vals.insert(to_number(s, dir + "/manifest.csv", k));
    b.axes.emplace_back(vals.begin(), vals.end());
  }
  std::set<double> ops;
  for (size_t r = 0; r < b.records.size(); ++r) {
    std::map<std::string, double> p;
    for (const auto& k : b.keys) p[k] = to_number(col[k][r], dir + "/manifest.csv", k);
    b.params.push_back(p);
    ops.insert(to_number(col[kSlotKey][r], dir + "/manifest.csv", kSlotKey));
  }
  b.openings.assign(ops.begin(), ops.end());
  return b;
}

/// Grid surface of one observable at one opening; empty `v` with `why` when a node has no finite ok value.
GridSurface grid_for(const BaseSweep& b, double slot, Observable o, std::string& why) {
  GridSurface g;
  g.axes = b.axes;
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
  g.v.resize(total);
  for (size_t i = 0; i < total; ++i) {
    size_t n = 0;
    g.v[i] = mean_finite(node[i], &n);
    if (n == 0) {
      why = node[i].empty() ? "the base sweep is not a full grid at this opening"
                            : "a base-sweep node has no ok run with a finite value";
      g.v.clear();
      return g;
    }
  }
  return g;
}

/// Mass loss and flow rate scatter in proportion to their value; angles by degrees.
bool relative_scale(Observable o) { return o == Observable::mass_loss || o == Observable::flow_rate; }

double floor_sigma(const DiagnoseConfig& c, Observable o, double measured) {
  return relative_scale(o) ? c.rel_noise_floor * std::abs(measured) : c.abs_noise_floor_deg;
}

std::string pct(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%+.0f %%", 100 * x);
  return buf;
}

}  // namespace

const char* to_string(AngleDelta a) {
  return a == AngleDelta::mean ? "mean" : a == AngleDelta::linear ? "linear" : "per_opening";
}

void pool_angle_delta(const std::vector<Datum>& data, AngleDelta mode, const std::vector<bool>& has_value,
                      std::vector<double>& delta) {
  if (mode == AngleDelta::per_opening) return;
  for (Observable o : {Observable::shear_angle, Observable::aor}) {
    std::vector<size_t> idx;
    for (size_t i = 0; i < data.size(); ++i)
      if (data[i].observable == o && has_value[i]) idx.push_back(i);
    if (idx.size() < 2) continue;
    double sx = 0, sy = 0;
    for (size_t i : idx) { sx += data[i].slot_width_m; sy += delta[i]; }
    const double n = static_cast<double>(idx.size()), mx = sx / n, my = sy / n;
    double sxx = 0, sxy = 0;
    for (size_t i : idx) {
      sxx += (data[i].slot_width_m - mx) * (data[i].slot_width_m - mx);
      sxy += (data[i].slot_width_m - mx) * (delta[i] - my);
    }
    const double slope = mode == AngleDelta::linear && sxx > 0 ? sxy / sxx : 0.0;
    for (size_t i : idx) delta[i] = my + slope * (data[i].slot_width_m - mx);
  }
}

Diagnosis diagnose(const DiagnoseInputs& in) {
  const DiagnoseConfig cfg = read_diagnose_config(in.config_file);
  const Measurements meas = read_measurements(in.measurements_file);
  const BaseSweep base = read_base_sweep(in.base_sweep_dir);
  Diagnosis d;
  d.config_file = in.config_file;
  d.angle_delta = cfg.angle_delta;
  d.measurements_file = in.measurements_file;
  d.base_sweep_dir = in.base_sweep_dir;
  d.base_keys = base.keys;
  for (size_t k = 0; k < base.keys.size(); ++k) d.base_axes[base.keys[k]] = base.axes[k];
  d.tied = base.tied;
  d.fixed = base.fixed;
  d.base_seeds_per_node = base.seeds_per_node;
  d.confirm_seeds_per_point = static_cast<int>(cfg.confirm_seeds.size());
  fs::create_directories(in.out_dir);
  const size_t nk = base.keys.size();

  // Data and base surfaces.
  std::vector<GridSurface> surf;
  for (size_t oi = 0; oi < meas.openings.size(); ++oi) {
    const auto& om = meas.openings[oi];
    bool in_sweep = false;
    for (double o : base.openings) in_sweep |= same_opening(o, om.slot_width_m);
    if (!in_sweep)
      throw InputError(in.measurements_file, "opening " + value_text(om.slot_width_m) + " m is not in the base sweep " +
                                                 in.base_sweep_dir);
    d.openings_m.push_back(om.slot_width_m);
    for (const auto& t : om.targets) {
      Datum x;
      x.opening = oi;
      x.slot_width_m = om.slot_width_m;
      x.observable = t.observable;
      x.measured = t.mean;
      x.half_width = t.half_width;
      if (!t.use) { d.dropped.push_back(x.label() + ": use = false in the measurement file"); continue; }
      std::string why;
      GridSurface g = grid_for(base, om.slot_width_m, t.observable, why);
      if (g.v.empty()) { d.dropped.push_back(x.label() + ": " + why); continue; }
      x.sigma = t.half_width;  // provisional scale for the first base fit; replaced after the noise runs
      d.data.push_back(x);
      surf.push_back(std::move(g));
    }
  }
  if (d.data.empty()) throw InputError(in.measurements_file, "no usable target (see the dropped list)");
  std::set<size_t> used_openings;
  for (const auto& x : d.data) used_openings.insert(x.opening);
  if (used_openings.size() < 2)
    throw InputError(in.measurements_file, "the held-out test needs data at two openings at least");

  std::vector<double> lo(nk), hi(nk);
  for (size_t k = 0; k < nk; ++k) { lo[k] = base.axes[k].front(); hi[k] = base.axes[k].back(); }
  auto theta_map = [&](const std::vector<double>& x) {
    std::map<std::string, double> p;
    for (size_t k = 0; k < nk; ++k) p[base.keys[k]] = round4(x[k]);
    return p;
  };
  // Fit of a model (base, or base + delta of one candidate) to the data in `train`.
  using Predict = std::function<double(size_t, const std::vector<double>&)>;
  auto fit = [&](const Predict& pred, const std::vector<double>& flo, const std::vector<double>& fhi,
                 const std::vector<size_t>& train) {
    auto obj = [&](const std::vector<double>& x) {
      double s = 0;
      for (size_t i : train) {
        const double r = (pred(i, x) - d.data[i].measured) / d.data[i].sigma;
        s += r * r;
      }
      return s;
    };
    std::vector<double> x = minimise(obj, flo, fhi);
    for (double& v : x) v = round4(v);
    ModelFit f;
    for (size_t i = 0; i < d.data.size(); ++i) f.predicted.push_back(pred(i, x));
    f.chi2 = obj(x);
    f.params = theta_map(x);
    return std::make_pair(f, x);
  };
  const Predict base_pred = [&](size_t i, const std::vector<double>& x) { return surf[i].eval(x); };
  std::vector<size_t> all(d.data.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;

  // 1. Base optimum on every opening, with the tolerance bands as provisional scales.
  const std::vector<double> theta0 = fit(base_pred, lo, hi, all).second;
  d.optimum = theta_map(theta0);

  // Assignment of a run at base parameters x (+ candidate), an opening and a seed.
  auto point = [&](const std::vector<double>& x, double slot, int seed, const Candidate* cand, double strength) {
    Assignment a;
    for (const auto& [k, v] : base.fixed) a[k] = v;
    for (size_t k = 0; k < nk; ++k) a[base.keys[k]] = value_text(round4(x[k]));
    for (const auto& [k, src] : base.tied) a[k] = a.at(src);
    a[kSlotKey] = value_text(slot);
    a[kSeedKey] = std::to_string(seed);
    if (cand) {
      for (const auto& [k, v] : cand->on) a[k] = v;
      a[cand->key] = value_text(strength);
    }
    return a;
  };
  const RunOptions& ro = in.run;

  // 2. Noise: repeated runs at the base optimum.
  std::vector<Assignment> pts;
  for (double slot : d.openings_m)
    for (int s : cfg.noise_seeds) pts.push_back(point(theta0, slot, s, nullptr, 0));
  const auto noise_runs = run_points((fs::path(in.out_dir) / "noise").string(), cfg.base_case, pts, ro, cfg.angles,
                                     d.solver_runs, "noise runs at the base optimum");
  auto runs_at = [&](const std::vector<RunRecord>& recs, const std::vector<Assignment>& p, double slot, int seed) {
    for (size_t i = 0; i < p.size(); ++i)
      if (same_opening(to_number(p[i].at(kSlotKey), "", kSlotKey), slot) && p[i].at(kSeedKey) == std::to_string(seed))
        return &recs[i];
    return static_cast<const RunRecord*>(nullptr);
  };
  {
    // sigma of each datum: the standard error of a difference of two means, sqrt(s_meas^2 / reps + s_sim^2 / n).
    // s_meas is the measured repetition scatter, pooled per observable over the openings (relative for mass loss
    // and flow rate, in degrees for angles): 3 repetitions alone give 2 degrees of freedom. s_sim is the seed
    // scatter of the noise runs at the base optimum, n the seeds a prediction averages. Dividing by n matters: a
    // fit pushed into the bistable (arching-or-flowing) regime scatters widely, and one-seed units hid its misfit.
    auto target_of = [&](const Datum& x) -> const Target* {
      for (const auto& tg : meas.openings[x.opening].targets)
        if (tg.observable == x.observable) return &tg;
      return nullptr;
    };
    std::map<Observable, std::pair<double, int>> pooled;  // sum of variances, count
    for (const auto& x : d.data) {
      const Target* tg = target_of(x);
      if (!tg || !std::isfinite(tg->rep_std) || tg->reps < 2) continue;
      const double v = relative_scale(x.observable) ? tg->rep_std / std::abs(x.measured) : tg->rep_std;
      if (!std::isfinite(v)) continue;
      pooled[x.observable].first += v * v;
      pooled[x.observable].second += 1;
    }
    std::vector<Datum> kept;
    std::vector<GridSurface> kept_surf;
    for (size_t i = 0; i < d.data.size(); ++i) {
      auto& x = d.data[i];
      std::vector<double> v;
      for (int s : cfg.noise_seeds) v.push_back(value_of(*runs_at(noise_runs, pts, x.slot_width_m, s), x.observable));
      size_t n = 0;
      const double m = mean_finite(v, &n);
      if (n < 2) { d.dropped.push_back(x.label() + ": fewer than 2 noise runs gave a value"); continue; }
      const double sd = std_finite(v);
      const Target* tg = target_of(x);
      const auto pit = pooled.find(x.observable);
      double s_meas = 0, reps = 0;
      if (pit != pooled.end() && tg && tg->reps >= 2) {
        const double p = std::sqrt(pit->second.first / pit->second.second);
        s_meas = relative_scale(x.observable) ? p * std::abs(x.measured) : p;
        reps = tg->reps;
      }
      auto sigma_for = [&](double n_pred) {
        const double var = sd * sd / n_pred + (reps > 0 ? s_meas * s_meas / reps : 0.0);
        return std::max(std::sqrt(var), floor_sigma(cfg, x.observable, x.measured));
      };
      x.sigma = sigma_for(base.seeds_per_node);
      x.sigma_confirm = sigma_for(static_cast<double>(cfg.confirm_seeds.size()));
      x.sigma_noise_mean = sigma_for(static_cast<double>(n));
      x.rep_scatter = s_meas;
      x.rep_var_of_mean = reps > 0 ? s_meas * s_meas / reps : 0.0;
      x.rep_scatter_pooled = reps > 0;
      d.noise_mean.push_back(m);
      d.noise_std.push_back(sd);
      kept.push_back(x);
      kept_surf.push_back(std::move(surf[i]));
    }
    d.data = kept;
    surf = std::move(kept_surf);
  }
  all.resize(d.data.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  used_openings.clear();
  for (const auto& x : d.data) used_openings.insert(x.opening);
  if (used_openings.size() < 2) throw RunError("after the noise runs fewer than two openings have usable data");
  d.base_all = fit(base_pred, lo, hi, all).first;
  for (size_t i = 0; i < d.data.size(); ++i) d.surrogate_at_optimum.push_back(base_pred(i, theta0));

  // What the base fit gets wrong, from the noise runs (real simulations at the optimum, mean of the seeds).
  for (Observable o : kObservables) {
    std::vector<size_t> idx;
    for (size_t i = 0; i < d.data.size(); ++i)
      if (d.data[i].observable == o) idx.push_back(i);
    if (idx.empty()) continue;
    int over = 0, under = 0, ok = 0;
    std::string detail;
    for (size_t i : idx) {
      const double diff = d.noise_mean[i] - d.data[i].measured;
      const double rel = diff / std::abs(d.data[i].measured);
      if (std::abs(diff) <= d.data[i].half_width) ++ok;
      else if (diff > 0) ++over;
      else ++under;
      char mm[32];
      std::snprintf(mm, sizeof mm, " at %.0f mm", d.data[i].slot_width_m * 1000);
      detail += (detail.empty() ? "" : ", ") + pct(rel) + mm;
    }
    const std::string name = o == Observable::mass_loss ? "mass loss"
                             : o == Observable::aor     ? "AOR"
                             : o == Observable::flow_rate ? "flow rate"
                                                          : "shear angle";
    const int n = static_cast<int>(idx.size());
    std::string s;
    if (ok == n) s = name + " matched within tolerance at every opening";
    else if (over + ok == n && over > 0) s = name + (over == n ? " over-predicted at every opening" : " over-predicted where not matched");
    else if (under + ok == n && under > 0) s = name + (under == n ? " under-predicted at every opening" : " under-predicted where not matched");
    else s = name + " mixed: over-predicted at some openings, under-predicted at others";
    d.pattern.push_back(s + " (" + detail + ")");
    // A second misfit a mean hides: the base optimum scattering far more than the measured repetitions (a fit
    // pushed into the bistable arching-or-flowing regime). A hint, not a test: with 3 runs against a pooled
    // scatter, a factor 2 in standard deviation happens by chance in about 8 % of data (F with 2 and 6 dof).
    std::string wide;
    for (size_t i : idx)
      if (d.data[i].rep_scatter_pooled && d.noise_std[i] > 2 * d.data[i].rep_scatter) {
        char mm[64];
        std::snprintf(mm, sizeof mm, "%.1fx at %.0f mm", d.noise_std[i] / d.data[i].rep_scatter,
                      d.data[i].slot_width_m * 1000);
        wide += (wide.empty() ? "" : ", ") + std::string(mm);
      }
    if (!wide.empty())
      d.pattern.push_back(name + ": the base optimum's runs scatter more than the measured repetitions (" + wide + ")");
  }

  // 3. Leave-one-opening-out folds.
  auto folds_of = [&](const Predict& pred, const std::vector<double>& flo, const std::vector<double>& fhi,
                      std::vector<std::vector<double>>* xs) {
    std::vector<FoldResult> out;
    for (size_t oi : used_openings) {
      FoldResult f;
      f.held_out = oi;
      std::vector<size_t> train;
      for (size_t i = 0; i < d.data.size(); ++i) (d.data[i].opening == oi ? f.test : train).push_back(i);
      auto fx = fit(pred, flo, fhi, train);
      f.fit = fx.first;
      if (xs) xs->push_back(fx.second);
      out.push_back(f);
    }
    return out;
  };
  auto heldout_rms = [&](const std::vector<FoldResult>& fs_, bool confirmed) {
    double s = 0;
    size_t n = 0;
    for (const auto& f : fs_)
      for (size_t j = 0; j < f.test.size(); ++j) {
        const size_t i = f.test[j];
        const double p = confirmed ? f.confirmed[j] : f.fit.predicted[i];
        if (!std::isfinite(p)) continue;
        const double sg = confirmed ? f.confirmed_sigma[j] : d.data[i].sigma;
        const double r = (p - d.data[i].measured) / sg;
        s += r * r;
        ++n;
      }
    return n ? std::sqrt(s / n) : kNaN;
  };
  std::vector<std::vector<double>> base_x;
  d.base_folds = folds_of(base_pred, lo, hi, &base_x);
  d.base_heldout_error = heldout_rms(d.base_folds, false);
  double n_train = 0;
  for (const auto& f : d.base_folds) n_train += static_cast<double>(d.data.size() - f.test.size());
  n_train /= static_cast<double>(d.base_folds.size());
  const double penalty = n_train > 1 ? std::sqrt(n_train / (n_train - 1)) : 1e9;

  // 4. Candidates. Round 1: paired runs at the base optimum, one level at a time; the delta is added to the base
  // surface. A hidden effect pulls the base optimum away from the truth, and the delta depends on where it is
  // measured, so round 2 measures it again at the extended model's round-1 optimum (when that moved) and refits.
  std::vector<std::vector<std::vector<double>>> cand_x(cfg.candidates.size());
  auto moved = [&](const std::vector<double>& a, const std::vector<double>& b) {
    for (size_t k = 0; k < nk; ++k)
      if (std::abs(a[k] - b[k]) > 0.05 * (hi[k] - lo[k])) return true;
    return false;
  };
  for (size_t c = 0; c < cfg.candidates.size(); ++c) {
    const Candidate& cand = cfg.candidates[c];
    CandidateResult cr;
    cr.candidate = cand;
    const std::string dir = (fs::path(in.out_dir) / ("candidate_" + cand.name)).string();
    std::vector<double> centre = theta0;
    std::vector<Assignment> cp;  // every run of this candidate so far (one manifest, resumable)
    for (int round = 0; round < 2; ++round) {
      double base_value = 0;
      if (cand.base[0] == '=') {
        const std::string src = cand.base.substr(1);
        const auto it = std::find(base.keys.begin(), base.keys.end(), src);
        if (it != base.keys.end()) base_value = round4(centre[static_cast<size_t>(it - base.keys.begin())]);
        else if (base.fixed.count(src)) base_value = to_number(base.fixed.at(src), in.config_file, src);
        else throw InputError(in.config_file, "candidate " + cand.name + ": base '" + cand.base + "' names no base key");
      } else {
        base_value = to_number(cand.base, in.config_file, "candidate " + cand.name + ".base");
      }
      for (double level : cand.levels)
        for (double slot : d.openings_m)
          for (int s : cfg.delta_seeds) cp.push_back(point(centre, slot, s, &cand, level));
      if (round > 0)  // the paired base runs at the new centre (round 1 pairs with the noise runs)
        for (double slot : d.openings_m)
          for (int s : cfg.delta_seeds) cp.push_back(point(centre, slot, s, nullptr, 0));
      const auto recs = run_points(dir, cfg.base_case, cp, ro, cfg.angles, d.solver_runs,
                                   "candidate " + cand.name + (round ? " (round 2, re-centred)" : ""));
      auto find = [&](const Assignment& a) -> const RunRecord* {
        for (size_t k = 0; k < cp.size(); ++k)
          if (cp[k] == a) return &recs[k];
        return nullptr;
      };
      // Piecewise-linear delta over the strength, through (base_value, 0) and the levels.
      std::vector<double> nodes{base_value};
      std::vector<std::vector<double>> node_delta(1, std::vector<double>(d.data.size(), 0.0));
      cr.delta.clear();
      for (double level : cand.levels) {
        std::vector<double> dl(d.data.size());
        std::vector<bool> has_value(d.data.size(), false);
        for (size_t i = 0; i < d.data.size(); ++i) {
          std::vector<double> diffs;
          for (int s : cfg.delta_seeds) {
            const RunRecord* with = find(point(centre, d.data[i].slot_width_m, s, &cand, level));
            const RunRecord* without = round == 0 ? runs_at(noise_runs, pts, d.data[i].slot_width_m, s)
                                                  : find(point(centre, d.data[i].slot_width_m, s, nullptr, 0));
            diffs.push_back(value_of(*with, d.data[i].observable) - value_of(*without, d.data[i].observable));
          }
          size_t n = 0;
          dl[i] = mean_finite(diffs, &n);
          has_value[i] = n > 0;
          if (n == 0) dl[i] = 0;  // no value with the candidate on (e.g. no heap): no information, no change
        }
        // An angle's change scatters by several degrees from seed to seed on a small heap; pooled over the openings
        // it is estimated from all the paired runs of the level at once.
        pool_angle_delta(d.data, cfg.angle_delta, has_value, dl);
        cr.delta.push_back(dl);
        nodes.push_back(level);
        node_delta.push_back(dl);
      }
      std::vector<size_t> order(nodes.size());
      for (size_t k = 0; k < order.size(); ++k) order[k] = k;
      std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return nodes[a] < nodes[b]; });
      std::vector<double> sn;
      std::vector<std::vector<double>> sd;
      for (size_t k : order) {
        if (!sn.empty() && nodes[k] == sn.back()) continue;
        sn.push_back(nodes[k]);
        sd.push_back(node_delta[k]);
      }
      // Index of the base key the effect scales with, and its value at the centre (no scaling if absent or 0).
      int scale_k = -1;
      if (!cand.scale_with.empty()) {
        const auto it = std::find(base.keys.begin(), base.keys.end(), cand.scale_with);
        if (it == base.keys.end())
          throw InputError(in.config_file, "candidate " + cand.name + ": scale_with '" + cand.scale_with +
                                               "' is not a parameter of the base sweep");
        scale_k = static_cast<int>(it - base.keys.begin());
        if (!(centre[static_cast<size_t>(scale_k)] > 0)) scale_k = -1;
      }
      const double scale_centre = scale_k >= 0 ? centre[static_cast<size_t>(scale_k)] : 1.0;
      // A base tied to a base key ("=contact.ced_j_m3": AED = CED): the base surface at x already has the strength
      // at x's value of that key, so the extension changes the response by delta(p) - delta(x[key]).
      int tie_k = -1;
      if (cand.base[0] == '=') {
        const auto it = std::find(base.keys.begin(), base.keys.end(), cand.base.substr(1));
        if (it != base.keys.end()) tie_k = static_cast<int>(it - base.keys.begin());
      }
      const Predict ext = [&, sn, sd, scale_k, scale_centre, tie_k](size_t i, const std::vector<double>& x) {
        auto delta_at = [&](double strength) {
          const double p = std::clamp(strength, sn.front(), sn.back());
          for (size_t k = 0; k + 1 < sn.size(); ++k)
            if (p <= sn[k + 1]) {
              const double t = (p - sn[k]) / (sn[k + 1] - sn[k]);
              return sd[k][i] + t * (sd[k + 1][i] - sd[k][i]);
            }
          return sd.back()[i];
        };
        double dv = delta_at(x[nk]);
        if (tie_k >= 0) dv -= delta_at(x[static_cast<size_t>(tie_k)]);
        if (scale_k >= 0) dv *= x[static_cast<size_t>(scale_k)] / scale_centre;
        return surf[i].eval(x) + dv;
      };
      std::vector<double> elo = lo, ehi = hi;
      elo.push_back(sn.front());
      ehi.push_back(sn.back());
      const auto fx = fit(ext, elo, ehi, all);
      CandidateResult trial = cr;
      trial.base_value = base_value;
      trial.all_data = fx.first;
      trial.all_data.params[cand.key] = round4(fx.second[nk]);
      trial.centre = theta_map(centre);
      trial.rounds = round + 1;
      std::vector<std::vector<double>> xs;
      trial.folds = folds_of(ext, elo, ehi, &xs);
      for (size_t f = 0; f < trial.folds.size(); ++f) trial.folds[f].fit.params[cand.key] = round4(xs[f][nk]);
      trial.heldout_error = heldout_rms(trial.folds, false);
      // Round 2 replaces round 1 only when it predicts the held-out openings better: a re-centred delta can be
      // measured where the extension does little (e.g. AED varied at CED 0).
      if (round == 0 || trial.heldout_error < cr.heldout_error) {
        cr = trial;
        cand_x[c] = xs;
      }
      const std::vector<double> next(fx.second.begin(), fx.second.begin() + static_cast<long>(nk));
      if (round == 0 && !moved(next, centre)) break;
      centre = next;
    }
    cr.penalised_error = cr.heldout_error * penalty;
    cr.gain_pct = 100 * (d.base_heldout_error - cr.penalised_error) / d.base_heldout_error;
    d.candidates.push_back(cr);
  }

  // 5. Confirmation of the best-ranked candidates (`confirm_top`) and the base model: real runs at each fold's fitted
  // point on its held-out opening.
  std::vector<size_t> ranked(d.candidates.size());
  for (size_t c = 0; c < ranked.size(); ++c) ranked[c] = c;
  std::stable_sort(ranked.begin(), ranked.end(), [&](size_t x, size_t y) {
    return d.candidates[x].penalised_error < d.candidates[y].penalised_error;
  });
  ranked.resize(std::min(ranked.size(), static_cast<size_t>(cfg.confirm_top)));
  const size_t n_conf = cfg.confirm_seeds.size();
  {
    // Order of the runs: base and the first-ranked candidate interleaved per fold and seed, then the others.
    std::vector<Assignment> cp;
    auto cand_point = [&](size_t c, size_t f, double slot, int s) {
      return point(cand_x[c][f], slot, s, &d.candidates[c].candidate, round4(cand_x[c][f][nk]));
    };
    for (size_t f = 0; f < d.base_folds.size(); ++f) {
      const double slot = d.openings_m[d.base_folds[f].held_out];
      for (int s : cfg.confirm_seeds) {
        cp.push_back(point(base_x[f], slot, s, nullptr, 0));
        cp.push_back(cand_point(ranked[0], f, slot, s));
      }
    }
    for (size_t r = 1; r < ranked.size(); ++r)
      for (size_t f = 0; f < d.base_folds.size(); ++f)
        for (int s : cfg.confirm_seeds)
          cp.push_back(cand_point(ranked[r], f, d.openings_m[d.base_folds[f].held_out], s));
    std::string names;
    for (size_t c : ranked) names += (names.empty() ? "" : ", ") + d.candidates[c].candidate.name;
    const auto recs = run_points((fs::path(in.out_dir) / "confirm").string(), cfg.base_case, cp, ro, cfg.angles,
                                 d.solver_runs, "confirmation runs (base and " + names + ")");
    auto run_index = [&](size_t model, size_t f, size_t s) {  // model 0: base, r + 1: ranked[r]
      const size_t nf = d.base_folds.size();
      if (model <= 1) return (f * n_conf + s) * 2 + model;
      return 2 * nf * n_conf + ((model - 2) * nf + f) * n_conf + s;
    };
    // Seed scatter of each model's own confirmation runs, per observable: the mean of the per-fold sample variances
    // (relative for mass loss and flow rate, as the measured scatter is).
    std::vector<std::map<Observable, std::pair<double, int>>> own_var(ranked.size() + 1);
    for (size_t model = 0; model <= ranked.size(); ++model)
      for (size_t f = 0; f < d.base_folds.size(); ++f) {
        FoldResult& fr = model == 0 ? d.base_folds[f] : d.candidates[ranked[model - 1]].folds[f];
        fr.confirmed.assign(fr.test.size(), kNaN);
        for (size_t j = 0; j < fr.test.size(); ++j) {
          const Datum& x = d.data[fr.test[j]];
          std::vector<double> v;
          for (size_t s = 0; s < n_conf; ++s) v.push_back(value_of(recs[run_index(model, f, s)], x.observable));
          fr.confirmed[j] = mean_finite(v);
          double sd = std_finite(v);
          if (relative_scale(x.observable)) sd /= std::abs(x.measured);
          if (!std::isfinite(sd)) continue;
          own_var[model][x.observable].first += sd * sd;
          own_var[model][x.observable].second += 1;
        }
      }
    // With `own_runs`, a model's confirmed errors are in units of its own predictive scatter: an extension that makes
    // the flow or the heap more erratic predicts a noisier 3-seed mean than the base optimum's noise runs suggest,
    // and measured against their scatter a right model would be off by more than 1.
    for (size_t model = 0; model <= ranked.size(); ++model) {
      std::vector<double> sg(d.data.size());
      std::map<std::string, double>& out =
          model == 0 ? d.base_confirm_scatter : d.candidates[ranked[model - 1]].confirm_scatter;
      for (size_t i = 0; i < d.data.size(); ++i) {
        const Datum& x = d.data[i];
        sg[i] = x.sigma_confirm;
        const auto it = own_var[model].find(x.observable);
        if (!cfg.confirm_own_scatter || it == own_var[model].end()) continue;
        const double s_rel = std::sqrt(it->second.first / it->second.second);
        out[key_of(x.observable)] = s_rel;
        const double s_own = relative_scale(x.observable) ? s_rel * std::abs(x.measured) : s_rel;
        sg[i] = std::max(std::sqrt(x.rep_var_of_mean + s_own * s_own / static_cast<double>(n_conf)),
                         floor_sigma(cfg, x.observable, x.measured));
      }
      std::vector<FoldResult>& folds = model == 0 ? d.base_folds : d.candidates[ranked[model - 1]].folds;
      for (FoldResult& fr : folds) {
        fr.confirmed_sigma.clear();
        for (size_t i : fr.test) fr.confirmed_sigma.push_back(sg[i]);
      }
      double& err = model == 0 ? d.base_confirmed_error : d.candidates[ranked[model - 1]].confirmed_error;
      err = heldout_rms(folds, true);
    }
  }
  d.confirm_own_scatter = cfg.confirm_own_scatter;
  // The candidate the decision tests: among the confirmed ones whose surrogate shows the cut, the lowest confirmed
  // error; the first-ranked when none does.
  const double e0 = d.base_heldout_error;
  auto sur_gain_of = [&](const CandidateResult& c) {
    return c.penalised_error <= (1 - cfg.min_rel_gain_surrogate) * e0 &&
           e0 - c.penalised_error >= cfg.min_abs_gain_surrogate;
  };
  int best = static_cast<int>(ranked[0]);
  for (size_t c : ranked)
    if (sur_gain_of(d.candidates[c]) &&
        (!sur_gain_of(d.candidates[static_cast<size_t>(best)]) ||
         d.candidates[c].confirmed_error < d.candidates[static_cast<size_t>(best)].confirmed_error))
      best = static_cast<int>(c);
  d.best_candidate = best;
  d.confirmed_candidates = static_cast<int>(ranked.size());

  // 6. Decision.
  const CandidateResult& b = d.candidates[static_cast<size_t>(best)];
  const double e0c = d.base_confirmed_error;
  const bool misfit = e0c >= cfg.min_base_error;
  const bool sur_gain = sur_gain_of(b);
  const bool conf_gain = b.confirmed_error <= (1 - cfg.min_rel_gain) * e0c && e0c - b.confirmed_error >= cfg.min_abs_gain;
  char buf[600];
  if (misfit && sur_gain && conf_gain) {
    d.named_cause = b.candidate.name;
    d.gain_pct = 100 * (e0c - b.confirmed_error) / e0c;
    std::snprintf(buf, sizeof buf,
                  "%s: held-out error %.2f -> %.2f noise units (surrogate, penalised), %.2f -> %.2f in confirmation "
                  "runs: a cut of %.0f %%, beyond the noise (thresholds: base >= %.2f, cut >= %.0f %% and >= %.2f units "
                  "confirmed, >= %.0f %% and >= %.2f units in the surrogate).",
                  b.candidate.name.c_str(), e0, b.penalised_error, e0c, b.confirmed_error, d.gain_pct,
                  cfg.min_base_error, 100 * cfg.min_rel_gain, cfg.min_abs_gain, 100 * cfg.min_rel_gain_surrogate,
                  cfg.min_abs_gain_surrogate);
  } else {
    d.named_cause = "none";
    std::string why;
    if (!misfit) why = "the base model's held-out error is within the noise";
    else if (!sur_gain) why = "no candidate lowers the penalised held-out error enough";
    else why = "the best candidate's gain was not confirmed by the confirmation runs";
    std::snprintf(buf, sizeof buf,
                  "none: %s (base %.2f surrogate / %.2f confirmed noise units; best candidate %s %.2f penalised / "
                  "%.2f confirmed; thresholds: base >= %.2f, cut >= %.0f %% and >= %.2f units confirmed, >= %.0f "
                  "%% and >= %.2f units in the surrogate).",
                  why.c_str(), e0, e0c, b.candidate.name.c_str(), b.penalised_error, b.confirmed_error,
                  cfg.min_base_error, 100 * cfg.min_rel_gain, cfg.min_abs_gain, 100 * cfg.min_rel_gain_surrogate,
                  cfg.min_abs_gain_surrogate);
  }
  d.verdict = buf;
  write_diagnosis(d, in.out_dir);
  return d;
}

}  // namespace dd::calib
