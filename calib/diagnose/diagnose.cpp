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

#include <Eigen/Dense>

#include "calib/errors.hpp"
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

/// Rounds to 4 significant digits: fitted points become readable run parameters.
double round4(double v) {
  if (v == 0 || !std::isfinite(v)) return v;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return std::strtod(buf, nullptr);
}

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

double std_finite(const std::vector<double>& v) {
  size_t n = 0;
  const double m = mean_finite(v, &n);
  if (n < 2) return kNaN;
  double s = 0;
  for (double x : v)
    if (std::isfinite(x)) s += (x - m) * (x - m);
  return std::sqrt(s / (n - 1));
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

const char* to_string(Finding f) {
  return f == Finding::explained ? "explained" : f == Finding::unexplained ? "unexplained" : "consistent";
}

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

namespace {

// One run of the loop: each stage a member, in the order diagnose() calls them; the members are what the stages
// hand on. docs/diagnose.md "Method" numbers the stages as the comments do.
class Loop {
 public:
  explicit Loop(const DiagnoseInputs& in);
  Diagnosis run();

 private:
  using Predict = std::function<double(size_t, const std::vector<double>&)>;
  using RunLookup = std::function<const RunRecord*(const Assignment&)>;
  using PairedLookup = std::function<const RunRecord*(double slot, int seed)>;
  /// A candidate's measured change of every datum: strengths (sorted, distinct) and the deltas at each.
  struct DeltaCurve {
    std::vector<double> strength;
    std::vector<std::vector<double>> delta;
  };
  struct Fit {
    ModelFit fit;
    std::vector<double> x;
  };

  void gather_data();
  void fit_base_optimum();
  void run_noise();
  void set_error_scales();
  void describe_base_misfit();
  void fit_base_folds();
  void run_candidates();
  CandidateResult fit_candidate(size_t c);
  double candidate_base_value(const Candidate& cand, const std::vector<double>& centre) const;
  DeltaCurve measure_delta(const Candidate& cand, const std::vector<double>& centre, double base_value,
                           const RunLookup& with_candidate, const PairedLookup& paired_base,
                           std::vector<std::vector<double>>& per_level) const;
  Predict extended_prediction(const Candidate& cand, const std::vector<double>& centre, DeltaCurve curve) const;
  void confirm();
  void choose_best();
  std::vector<double> prediction_variance(const Predict& pred, const std::vector<double>& x,
                                          const std::vector<size_t>& train, const std::vector<size_t>& test) const;
  void decide();

  std::map<std::string, double> theta_map(const std::vector<double>& x) const;
  Fit fit(const Predict& pred, const std::vector<double>& flo, const std::vector<double>& fhi,
          const std::vector<size_t>& train) const;
  Assignment point(const std::vector<double>& x, double slot, int seed, const Candidate* cand, double strength) const;
  const RunRecord* noise_run(double slot, int seed) const;
  std::vector<FoldResult> folds_of(const Predict& pred, const std::vector<double>& flo, const std::vector<double>& fhi,
                                   std::vector<std::vector<double>>* xs) const;
  double heldout_rms(const std::vector<FoldResult>& folds, bool confirmed) const;
  double surface_prediction(size_t i, const std::vector<double>& x) const { return surf_[i]->eval(x); }
  /// The base model: the base sweep's surface of each datum.
  Predict base_prediction() const {
    return [this](size_t i, const std::vector<double>& x) { return surface_prediction(i, x); };
  }

  const DiagnoseInputs& in_;
  const DiagnoseConfig cfg_;
  const Measurements meas_;
  const BaseSweep base_;
  const size_t nk_;
  Diagnosis d_;
  std::vector<std::unique_ptr<DatumSurface>> surf_;  ///< the base surrogate of each datum
  std::vector<double> lo_, hi_;    ///< the base sweep's bounds (each key's smallest and largest value)
  std::vector<size_t> all_;        ///< every datum
  std::set<size_t> used_openings_;
  std::vector<double> theta0_;     ///< the base optimum on every opening
  std::vector<Assignment> noise_points_;
  std::vector<RunRecord> noise_runs_;
  std::vector<std::vector<double>> base_x_;               ///< the base fit of each fold
  std::vector<std::vector<std::vector<double>>> cand_x_;  ///< each candidate's fit of each fold
  double penalty_ = 1;  ///< penalty of the extra parameter on a candidate's held-out error
  std::vector<size_t> ranked_;  ///< the candidates confirmed, best-ranked first
};

Loop::Loop(const DiagnoseInputs& in)
    : in_(in), cfg_(read_diagnose_config(in.config_file)), meas_(read_measurements(in.measurements_file)),
      base_(read_base_sweep(in.base_sweep_dirs, cfg_.surrogate.kind)), nk_(base_.keys.size()) {
  check_log_keys(base_, cfg_.surrogate, in.config_file);
  d_.config_file = in.config_file;
  d_.angle_delta = cfg_.angle_delta;
  d_.measurements_file = in.measurements_file;
  d_.base_sweep_dirs = in.base_sweep_dirs;
  d_.surrogate = cfg_.surrogate;
  d_.base_runs = base_.records.size();
  d_.base_keys = base_.keys;
  for (size_t k = 0; k < base_.keys.size(); ++k) d_.base_axes[base_.keys[k]] = base_.axes[k];
  d_.tied = base_.tied;
  d_.fixed = base_.fixed;
  d_.base_seeds_per_node = base_.seeds_per_node;
  d_.confirm_seeds_per_point = static_cast<int>(cfg_.confirm_seeds.size());
  lo_.resize(nk_);
  hi_.resize(nk_);
  for (size_t k = 0; k < nk_; ++k) {
    lo_[k] = base_.axes[k].front();
    hi_[k] = base_.axes[k].back();
  }
}

Diagnosis Loop::run() {
  fs::create_directories(in_.out_dir);
  gather_data();
  fit_base_optimum();
  run_noise();
  set_error_scales();
  describe_base_misfit();
  fit_base_folds();
  run_candidates();
  confirm();
  choose_best();
  decide();
  write_diagnosis(d_, in_.out_dir);
  return d_;
}

std::map<std::string, double> Loop::theta_map(const std::vector<double>& x) const {
  std::map<std::string, double> p;
  for (size_t k = 0; k < nk_; ++k) p[base_.keys[k]] = round4(x[k]);
  return p;
}

/// Fit of a model (base, or base + delta of one candidate) to the data in `train`.
Loop::Fit Loop::fit(const Predict& pred, const std::vector<double>& flo, const std::vector<double>& fhi,
                    const std::vector<size_t>& train) const {
  auto obj = [&](const std::vector<double>& x) {
    double s = 0;
    for (size_t i : train) {
      const double r = (pred(i, x) - d_.data[i].measured) / d_.data[i].sigma;
      s += r * r;
    }
    return s;
  };
  std::vector<double> x = minimise(obj, flo, fhi);
  for (double& v : x) v = round4(v);
  ModelFit f;
  for (size_t i = 0; i < d_.data.size(); ++i) f.predicted.push_back(pred(i, x));
  f.chi2 = obj(x);
  f.params = theta_map(x);
  return {f, x};
}

/// The assignment of a run at base parameters x (+ candidate at `strength`), an opening and a seed.
Assignment Loop::point(const std::vector<double>& x, double slot, int seed, const Candidate* cand,
                       double strength) const {
  Assignment a;
  for (const auto& [k, v] : base_.fixed) a[k] = v;
  for (size_t k = 0; k < nk_; ++k) a[base_.keys[k]] = value_text(round4(x[k]));
  for (const auto& [k, src] : base_.tied) a[k] = a.at(src);
  a[kSlotKey] = value_text(slot);
  a[kSeedKey] = std::to_string(seed);
  if (cand) {
    for (const auto& [k, v] : cand->on) a[k] = v;
    a[cand->key] = value_text(strength);
  }
  return a;
}

const RunRecord* Loop::noise_run(double slot, int seed) const {
  for (size_t i = 0; i < noise_points_.size(); ++i)
    if (same_opening(to_number(noise_points_[i].at(kSlotKey), "", kSlotKey), slot) &&
        noise_points_[i].at(kSeedKey) == std::to_string(seed))
      return &noise_runs_[i];
  return nullptr;
}

/// Data and base surfaces: every measured target at an opening of the base sweep whose surface exists.
void Loop::gather_data() {
  for (size_t oi = 0; oi < meas_.openings.size(); ++oi) {
    const auto& om = meas_.openings[oi];
    bool in_sweep = false;
    for (double o : base_.openings) in_sweep |= same_opening(o, om.slot_width_m);
    if (!in_sweep) {
      std::string dirs;
      for (const auto& dir : in_.base_sweep_dirs) dirs += (dirs.empty() ? "" : ", ") + dir;
      throw InputError(in_.measurements_file,
                       "opening " + value_text(om.slot_width_m) + " m is not in the base sweep " + dirs);
    }
    d_.openings_m.push_back(om.slot_width_m);
    for (const auto& t : om.targets) {
      Datum x;
      x.opening = oi;
      x.slot_width_m = om.slot_width_m;
      x.observable = t.observable;
      x.measured = t.mean;
      x.half_width = t.half_width;
      if (!t.use) { d_.dropped.push_back(x.label() + ": use = false in the measurement file"); continue; }
      std::string why;
      auto g = datum_surface(base_, om.slot_width_m, t.observable, cfg_.surrogate, why, &x.surrogate_loo);
      if (!g) { d_.dropped.push_back(x.label() + ": " + why); continue; }
      x.sigma = t.half_width;  // provisional scale for the first base fit; replaced after the noise runs
      d_.data.push_back(x);
      surf_.push_back(std::move(g));
    }
  }
  if (d_.data.empty()) throw InputError(in_.measurements_file, "no usable target (see the dropped list)");
  for (const auto& x : d_.data) used_openings_.insert(x.opening);
  if (used_openings_.size() < 2)
    throw InputError(in_.measurements_file, "the held-out test needs data at two openings at least");
  all_.resize(d_.data.size());
  for (size_t i = 0; i < all_.size(); ++i) all_[i] = i;
}

/// 1. The base optimum on every opening, with the tolerance bands as provisional scales.
void Loop::fit_base_optimum() {
  const Predict base_pred = base_prediction();
  theta0_ = fit(base_pred, lo_, hi_, all_).x;
  d_.optimum = theta_map(theta0_);
}

/// 2. Noise: repeated runs at the base optimum.
void Loop::run_noise() {
  for (double slot : d_.openings_m)
    for (int s : cfg_.noise_seeds) noise_points_.push_back(point(theta0_, slot, s, nullptr, 0));
  noise_runs_ = run_points((fs::path(in_.out_dir) / "noise").string(), cfg_.base_case, noise_points_, in_.run,
                           cfg_.angles, d_.solver_runs, "noise runs at the base optimum");
}

// sigma of each datum: the standard error of a difference of two means, sqrt(s_meas^2 / reps + s_sim^2 / n).
// s_meas is the measured repetition scatter, pooled per observable over the openings (relative for mass loss and
// flow rate, in degrees for angles): 3 repetitions alone give 2 degrees of freedom. s_sim is the seed scatter of
// the noise runs at the base optimum, n the seeds a prediction averages. Dividing by n matters: a fit pushed into
// the bistable (arching-or-flowing) regime scatters widely, and one-seed units hid its misfit. Then the base fit
// on every opening in these units.
void Loop::set_error_scales() {
  auto target_of = [&](const Datum& x) -> const Target* {
    for (const auto& tg : meas_.openings[x.opening].targets)
      if (tg.observable == x.observable) return &tg;
    return nullptr;
  };
  std::map<Observable, std::pair<double, int>> pooled;  // sum of variances, count
  for (const auto& x : d_.data) {
    const Target* tg = target_of(x);
    if (!tg || !std::isfinite(tg->rep_std) || tg->reps < 2) continue;
    const double v = relative_scale(x.observable) ? tg->rep_std / std::abs(x.measured) : tg->rep_std;
    if (!std::isfinite(v)) continue;
    pooled[x.observable].first += v * v;
    pooled[x.observable].second += 1;
  }
  std::vector<Datum> kept;
  std::vector<std::unique_ptr<DatumSurface>> kept_surf;
  for (size_t i = 0; i < d_.data.size(); ++i) {
    auto& x = d_.data[i];
    std::vector<double> v;
    for (int s : cfg_.noise_seeds) v.push_back(value_of(*noise_run(x.slot_width_m, s), x.observable));
    size_t n = 0;
    const double m = mean_finite(v, &n);
    if (n < 2) { d_.dropped.push_back(x.label() + ": fewer than 2 noise runs gave a value"); continue; }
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
      return std::max(std::sqrt(var), floor_sigma(cfg_, x.observable, x.measured));
    };
    x.sigma = sigma_for(base_.seeds_per_node);
    x.sigma_confirm = sigma_for(static_cast<double>(cfg_.confirm_seeds.size()));
    x.sigma_noise_mean = sigma_for(static_cast<double>(n));
    x.rep_scatter = s_meas;
    x.rep_var_of_mean = reps > 0 ? s_meas * s_meas / reps : 0.0;
    x.rep_scatter_pooled = reps > 0;
    d_.noise_mean.push_back(m);
    d_.noise_std.push_back(sd);
    kept.push_back(x);
    kept_surf.push_back(std::move(surf_[i]));
  }
  d_.data = kept;
  surf_ = std::move(kept_surf);
  all_.resize(d_.data.size());
  for (size_t i = 0; i < all_.size(); ++i) all_[i] = i;
  used_openings_.clear();
  for (const auto& x : d_.data) used_openings_.insert(x.opening);
  if (used_openings_.size() < 2) throw RunError("after the noise runs fewer than two openings have usable data");
  const Predict base_pred = base_prediction();
  d_.base_all = fit(base_pred, lo_, hi_, all_).fit;
  for (size_t i = 0; i < d_.data.size(); ++i) d_.surrogate_at_optimum.push_back(base_pred(i, theta0_));
}

/// What the base fit gets wrong, from the noise runs (real simulations at the optimum, mean of the seeds).
void Loop::describe_base_misfit() {
  for (Observable o : kObservables) {
    std::vector<size_t> idx;
    for (size_t i = 0; i < d_.data.size(); ++i)
      if (d_.data[i].observable == o) idx.push_back(i);
    if (idx.empty()) continue;
    int over = 0, under = 0, ok = 0;
    std::string detail;
    for (size_t i : idx) {
      const double diff = d_.noise_mean[i] - d_.data[i].measured;
      const double rel = diff / std::abs(d_.data[i].measured);
      if (std::abs(diff) <= d_.data[i].half_width) ++ok;
      else if (diff > 0) ++over;
      else ++under;
      char mm[32];
      std::snprintf(mm, sizeof mm, " at %.0f mm", d_.data[i].slot_width_m * 1000);
      detail += (detail.empty() ? "" : ", ") + pct(rel) + mm;
    }
    const std::string name = o == Observable::mass_loss   ? "mass loss"
                             : o == Observable::aor       ? "AOR"
                             : o == Observable::flow_rate ? "flow rate"
                                                          : "shear angle";
    const int n = static_cast<int>(idx.size());
    std::string s;
    if (ok == n) s = name + " matched within tolerance at every opening";
    else if (over + ok == n && over > 0) s = name + (over == n ? " over-predicted at every opening" : " over-predicted where not matched");
    else if (under + ok == n && under > 0) s = name + (under == n ? " under-predicted at every opening" : " under-predicted where not matched");
    else s = name + " mixed: over-predicted at some openings, under-predicted at others";
    d_.pattern.push_back(s + " (" + detail + ")");
    // A second misfit a mean hides: the base optimum scattering far more than the measured repetitions (a fit
    // pushed into the bistable arching-or-flowing regime). A hint, not a test: with 3 runs against a pooled
    // scatter, a factor 2 in standard deviation happens by chance in about 8 % of data (F with 2 and 6 dof).
    std::string wide;
    for (size_t i : idx)
      if (d_.data[i].rep_scatter_pooled && d_.noise_std[i] > 2 * d_.data[i].rep_scatter) {
        char mm[64];
        std::snprintf(mm, sizeof mm, "%.1fx at %.0f mm", d_.noise_std[i] / d_.data[i].rep_scatter,
                      d_.data[i].slot_width_m * 1000);
        wide += (wide.empty() ? "" : ", ") + std::string(mm);
      }
    if (!wide.empty())
      d_.pattern.push_back(name + ": the base optimum's runs scatter more than the measured repetitions (" + wide + ")");
  }
}

/// The fits of `pred` without each opening in turn; `xs` gets each fold's fitted point.
std::vector<FoldResult> Loop::folds_of(const Predict& pred, const std::vector<double>& flo,
                                       const std::vector<double>& fhi, std::vector<std::vector<double>>* xs) const {
  std::vector<FoldResult> out;
  for (size_t oi : used_openings_) {
    FoldResult f;
    f.held_out = oi;
    std::vector<size_t> train;
    for (size_t i = 0; i < d_.data.size(); ++i) (d_.data[i].opening == oi ? f.test : train).push_back(i);
    Fit fx = fit(pred, flo, fhi, train);
    f.fit = fx.fit;
    if (xs) xs->push_back(fx.x);
    out.push_back(f);
  }
  return out;
}

/// RMS of the held-out data's errors in noise units: the surrogate's predictions or the confirmation runs'.
double Loop::heldout_rms(const std::vector<FoldResult>& folds, bool confirmed) const {
  double s = 0;
  size_t n = 0;
  for (const auto& f : folds)
    for (size_t j = 0; j < f.test.size(); ++j) {
      const size_t i = f.test[j];
      const double p = confirmed ? f.confirmed[j] : f.fit.predicted[i];
      if (!std::isfinite(p)) continue;
      const double sg = confirmed ? f.confirmed_sigma[j] : d_.data[i].sigma;
      const double r = (p - d_.data[i].measured) / sg;
      s += r * r;
      ++n;
    }
  return n ? std::sqrt(s / n) : kNaN;
}

/// 3. Leave-one-opening-out folds of the base model, and the penalty of one more parameter.
void Loop::fit_base_folds() {
  const Predict base_pred = base_prediction();
  d_.base_folds = folds_of(base_pred, lo_, hi_, &base_x_);
  d_.base_heldout_error = heldout_rms(d_.base_folds, false);
  double n_train = 0;
  for (const auto& f : d_.base_folds) n_train += static_cast<double>(d_.data.size() - f.test.size());
  n_train /= static_cast<double>(d_.base_folds.size());
  penalty_ = n_train > 1 ? std::sqrt(n_train / (n_train - 1)) : 1e9;
}

/// 4. Candidates, one at a time (fit_candidate).
void Loop::run_candidates() {
  cand_x_.assign(cfg_.candidates.size(), {});
  for (size_t c = 0; c < cfg_.candidates.size(); ++c) {
    CandidateResult cr = fit_candidate(c);
    cr.penalised_error = cr.heldout_error * penalty_;
    cr.gain_pct = 100 * (d_.base_heldout_error - cr.penalised_error) / d_.base_heldout_error;
    d_.candidates.push_back(cr);
  }
}

/// The strength at which a candidate gives the base model at `centre`: a number, or "=KEY", the value of a base
/// or fixed key (AED = CED).
double Loop::candidate_base_value(const Candidate& cand, const std::vector<double>& centre) const {
  if (cand.base[0] != '=') return to_number(cand.base, in_.config_file, "candidate " + cand.name + ".base");
  const std::string src = cand.base.substr(1);
  const auto it = std::find(base_.keys.begin(), base_.keys.end(), src);
  if (it != base_.keys.end()) return round4(centre[static_cast<size_t>(it - base_.keys.begin())]);
  if (base_.fixed.count(src)) return to_number(base_.fixed.at(src), in_.config_file, src);
  throw InputError(in_.config_file, "candidate " + cand.name + ": base '" + cand.base + "' names no base key");
}

/// The change of every datum with the candidate at each level against its paired base run, seed by seed, as a
/// piecewise-linear curve over the strength through (base_value, 0) and the levels. `per_level` gets the deltas of
/// the levels in the config's order.
Loop::DeltaCurve Loop::measure_delta(const Candidate& cand, const std::vector<double>& centre, double base_value,
                                     const RunLookup& with_candidate, const PairedLookup& paired_base,
                                     std::vector<std::vector<double>>& per_level) const {
  std::vector<double> nodes{base_value};
  std::vector<std::vector<double>> node_delta(1, std::vector<double>(d_.data.size(), 0.0));
  per_level.clear();
  for (double level : cand.levels) {
    std::vector<double> dl(d_.data.size());
    std::vector<bool> has_value(d_.data.size(), false);
    for (size_t i = 0; i < d_.data.size(); ++i) {
      std::vector<double> diffs;
      for (int s : cfg_.delta_seeds) {
        const RunRecord* with = with_candidate(point(centre, d_.data[i].slot_width_m, s, &cand, level));
        const RunRecord* without = paired_base(d_.data[i].slot_width_m, s);
        diffs.push_back(value_of(*with, d_.data[i].observable) - value_of(*without, d_.data[i].observable));
      }
      size_t n = 0;
      dl[i] = mean_finite(diffs, &n);
      has_value[i] = n > 0;
      if (n == 0) dl[i] = 0;  // no value with the candidate on (e.g. no heap): no information, no change
    }
    // An angle's change scatters by several degrees from seed to seed on a small heap; pooled over the openings it
    // is estimated from all the paired runs of the level at once.
    pool_angle_delta(d_.data, cfg_.angle_delta, has_value, dl);
    per_level.push_back(dl);
    nodes.push_back(level);
    node_delta.push_back(dl);
  }
  std::vector<size_t> order(nodes.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return nodes[a] < nodes[b]; });
  DeltaCurve curve;
  for (size_t k : order) {
    if (!curve.strength.empty() && nodes[k] == curve.strength.back()) continue;
    curve.strength.push_back(nodes[k]);
    curve.delta.push_back(node_delta[k]);
  }
  return curve;
}

/// The extended model: the base surface plus the candidate's delta at the strength x[nk] (the last coordinate).
Loop::Predict Loop::extended_prediction(const Candidate& cand, const std::vector<double>& centre,
                                        DeltaCurve curve) const {
  // Index of the base key the effect scales with, and its value at the centre (no scaling if absent or 0).
  int scale_k = -1;
  if (!cand.scale_with.empty()) {
    const auto it = std::find(base_.keys.begin(), base_.keys.end(), cand.scale_with);
    if (it == base_.keys.end())
      throw InputError(in_.config_file, "candidate " + cand.name + ": scale_with '" + cand.scale_with +
                                            "' is not a parameter of the base sweep");
    scale_k = static_cast<int>(it - base_.keys.begin());
    if (!(centre[static_cast<size_t>(scale_k)] > 0)) scale_k = -1;
  }
  const double scale_centre = scale_k >= 0 ? centre[static_cast<size_t>(scale_k)] : 1.0;
  // A base tied to a base key ("=contact.ced_j_m3": AED = CED): the base surface at x already has the strength at
  // x's value of that key, so the extension changes the response by delta(p) - delta(x[key]).
  int tie_k = -1;
  if (cand.base[0] == '=') {
    const auto it = std::find(base_.keys.begin(), base_.keys.end(), cand.base.substr(1));
    if (it != base_.keys.end()) tie_k = static_cast<int>(it - base_.keys.begin());
  }
  const size_t nk = nk_;
  return [this, nk, sn = std::move(curve.strength), sd = std::move(curve.delta), scale_k, scale_centre, tie_k](
             size_t i, const std::vector<double>& x) {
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
    return surface_prediction(i, x) + dv;
  };
}

// Round 1: paired runs at the base optimum, one level at a time; the delta is added to the base surface. A hidden
// effect pulls the base optimum away from the truth, and the delta depends on where it is measured, so round 2
// measures it again at the extended model's round-1 optimum (when that moved) and refits.
CandidateResult Loop::fit_candidate(size_t c) {
  const Candidate& cand = cfg_.candidates[c];
  auto moved = [&](const std::vector<double>& a, const std::vector<double>& b) {
    for (size_t k = 0; k < nk_; ++k)
      if (std::abs(a[k] - b[k]) > 0.05 * (hi_[k] - lo_[k])) return true;
    return false;
  };
  CandidateResult cr;
  cr.candidate = cand;
  const std::string dir = (fs::path(in_.out_dir) / ("candidate_" + cand.name)).string();
  std::vector<double> centre = theta0_;
  std::vector<Assignment> cp;  // every run of this candidate so far (one manifest, resumable)
  for (int round = 0; round < 2; ++round) {
    const double base_value = candidate_base_value(cand, centre);
    for (double level : cand.levels)
      for (double slot : d_.openings_m)
        for (int s : cfg_.delta_seeds) cp.push_back(point(centre, slot, s, &cand, level));
    if (round > 0)  // the paired base runs at the new centre (round 1 pairs with the noise runs)
      for (double slot : d_.openings_m)
        for (int s : cfg_.delta_seeds) cp.push_back(point(centre, slot, s, nullptr, 0));
    const auto recs = run_points(dir, cfg_.base_case, cp, in_.run, cfg_.angles, d_.solver_runs,
                                 "candidate " + cand.name + (round ? " (round 2, re-centred)" : ""));
    const RunLookup find = [&](const Assignment& a) -> const RunRecord* {
      for (size_t k = 0; k < cp.size(); ++k)
        if (cp[k] == a) return &recs[k];
      return nullptr;
    };
    const PairedLookup paired_base = [&](double slot, int s) {
      return round == 0 ? noise_run(slot, s) : find(point(centre, slot, s, nullptr, 0));
    };
    DeltaCurve curve = measure_delta(cand, centre, base_value, find, paired_base, cr.delta);
    std::vector<double> elo = lo_, ehi = hi_;
    elo.push_back(curve.strength.front());
    ehi.push_back(curve.strength.back());
    const Predict ext = extended_prediction(cand, centre, std::move(curve));
    const Fit fx = fit(ext, elo, ehi, all_);
    CandidateResult trial = cr;
    trial.base_value = base_value;
    trial.all_data = fx.fit;
    trial.all_data.params[cand.key] = round4(fx.x[nk_]);
    trial.centre = theta_map(centre);
    trial.rounds = round + 1;
    std::vector<std::vector<double>> xs;
    trial.folds = folds_of(ext, elo, ehi, &xs);
    for (size_t f = 0; f < trial.folds.size(); ++f) trial.folds[f].fit.params[cand.key] = round4(xs[f][nk_]);
    trial.heldout_error = heldout_rms(trial.folds, false);
    // Round 2 replaces round 1 only when it predicts the held-out openings better: a re-centred delta can be
    // measured where the extension does little (e.g. AED varied at CED 0).
    if (round == 0 || trial.heldout_error < cr.heldout_error) {
      cr = trial;
      cand_x_[c] = xs;
    }
    const std::vector<double> next(fx.x.begin(), fx.x.begin() + static_cast<long>(nk_));
    if (round == 0 && !moved(next, centre)) break;
    centre = next;
  }
  return cr;
}

/// 5. Confirmation of the best-ranked candidates (`confirm_top`) and the base model: real runs at each fold's fitted
/// point on its held-out opening.
void Loop::confirm() {
  ranked_.resize(d_.candidates.size());
  for (size_t c = 0; c < ranked_.size(); ++c) ranked_[c] = c;
  std::stable_sort(ranked_.begin(), ranked_.end(), [&](size_t x, size_t y) {
    return d_.candidates[x].penalised_error < d_.candidates[y].penalised_error;
  });
  for (size_t r = 0; r < ranked_.size(); ++r) d_.candidates[ranked_[r]].rank = static_cast<int>(r + 1);
  ranked_.resize(std::min(ranked_.size(), static_cast<size_t>(cfg_.confirm_top)));
  const size_t n_conf = cfg_.confirm_seeds.size();
  // Order of the runs: base and the first-ranked candidate interleaved per fold and seed, then the others.
  std::vector<Assignment> cp;
  auto cand_point = [&](size_t c, size_t f, double slot, int s) {
    return point(cand_x_[c][f], slot, s, &d_.candidates[c].candidate, round4(cand_x_[c][f][nk_]));
  };
  for (size_t f = 0; f < d_.base_folds.size(); ++f) {
    const double slot = d_.openings_m[d_.base_folds[f].held_out];
    for (int s : cfg_.confirm_seeds) {
      cp.push_back(point(base_x_[f], slot, s, nullptr, 0));
      cp.push_back(cand_point(ranked_[0], f, slot, s));
    }
  }
  for (size_t r = 1; r < ranked_.size(); ++r)
    for (size_t f = 0; f < d_.base_folds.size(); ++f)
      for (int s : cfg_.confirm_seeds) cp.push_back(cand_point(ranked_[r], f, d_.openings_m[d_.base_folds[f].held_out], s));
  std::string names;
  for (size_t c : ranked_) names += (names.empty() ? "" : ", ") + d_.candidates[c].candidate.name;
  const auto recs = run_points((fs::path(in_.out_dir) / "confirm").string(), cfg_.base_case, cp, in_.run, cfg_.angles,
                               d_.solver_runs, "confirmation runs (base and " + names + ")");
  auto run_index = [&](size_t model, size_t f, size_t s) {  // model 0: base, r + 1: ranked_[r]
    const size_t nf = d_.base_folds.size();
    if (model <= 1) return (f * n_conf + s) * 2 + model;
    return 2 * nf * n_conf + ((model - 2) * nf + f) * n_conf + s;
  };
  auto folds_of_model = [&](size_t model) -> std::vector<FoldResult>& {
    return model == 0 ? d_.base_folds : d_.candidates[ranked_[model - 1]].folds;
  };
  // Seed scatter of each model's own confirmation runs, per observable: the mean of the per-fold sample variances
  // (relative for mass loss and flow rate, as the measured scatter is).
  std::vector<std::map<Observable, std::pair<double, int>>> own_var(ranked_.size() + 1);
  for (size_t model = 0; model <= ranked_.size(); ++model)
    for (size_t f = 0; f < d_.base_folds.size(); ++f) {
      FoldResult& fr = folds_of_model(model)[f];
      fr.confirmed.assign(fr.test.size(), kNaN);
      for (size_t j = 0; j < fr.test.size(); ++j) {
        const Datum& x = d_.data[fr.test[j]];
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
  // With `with_fit`, every model's confirmed sigma adds the variance of the base fold fit's prediction: the same
  // widening for all models, so a candidate is not favoured for an uncertain fit of its own.
  std::vector<std::vector<double>> fit_var(d_.base_folds.size());
  for (size_t f = 0; f < d_.base_folds.size(); ++f) {
    const FoldResult& fr = d_.base_folds[f];
    fit_var[f].assign(fr.test.size(), 0.0);
    if (!cfg_.confirm_sigma_with_fit) continue;
    std::vector<size_t> train;
    for (size_t i = 0; i < d_.data.size(); ++i)
      if (d_.data[i].opening != fr.held_out) train.push_back(i);
    fit_var[f] = prediction_variance(base_prediction(), base_x_[f], train, fr.test);
  }
  d_.confirm_sigma_with_fit = cfg_.confirm_sigma_with_fit;
  // With `own_runs`, a model's confirmed errors are in units of its own predictive scatter: an extension that makes
  // the flow or the heap more erratic predicts a noisier 3-seed mean than the base optimum's noise runs suggest, and
  // measured against their scatter a right model would be off by more than 1.
  for (size_t model = 0; model <= ranked_.size(); ++model) {
    std::vector<double> sg(d_.data.size());
    std::map<std::string, double>& out =
        model == 0 ? d_.base_confirm_scatter : d_.candidates[ranked_[model - 1]].confirm_scatter;
    for (size_t i = 0; i < d_.data.size(); ++i) {
      const Datum& x = d_.data[i];
      sg[i] = x.sigma_confirm;
      const auto it = own_var[model].find(x.observable);
      if (!cfg_.confirm_own_scatter || it == own_var[model].end()) continue;
      const double s_rel = std::sqrt(it->second.first / it->second.second);
      out[key_of(x.observable)] = s_rel;
      const double s_own = relative_scale(x.observable) ? s_rel * std::abs(x.measured) : s_rel;
      sg[i] = std::max(std::sqrt(x.rep_var_of_mean + s_own * s_own / static_cast<double>(n_conf)),
                       floor_sigma(cfg_, x.observable, x.measured));
    }
    std::vector<FoldResult>& folds = folds_of_model(model);
    for (size_t f = 0; f < folds.size(); ++f) {
      FoldResult& fr = folds[f];
      fr.confirmed_sigma.clear();
      for (size_t j = 0; j < fr.test.size(); ++j) {
        const double s = sg[fr.test[j]];
        fr.confirmed_sigma.push_back(cfg_.confirm_sigma_with_fit ? std::sqrt(s * s + fit_var[f][j]) : s);
      }
    }
    double& err = model == 0 ? d_.base_confirmed_error : d_.candidates[ranked_[model - 1]].confirmed_error;
    err = heldout_rms(folds, true);
  }
  d_.confirm_own_scatter = cfg_.confirm_own_scatter;
}

/// 5b. The candidate the decision tests (candidate_to_test).
void Loop::choose_best() {
  d_.best_candidate = static_cast<int>(candidate_to_test(d_.candidates, ranked_, d_.base_heldout_error, cfg_));
  d_.confirmed_candidates = static_cast<int>(ranked_.size());
}

/// The variance of `pred`'s prediction of each `test` datum from a fit at `x` to the data in `train` (weights
/// 1 / sigma^2): g_t^T (J^T W J)^+ g_t with the gradients by central differences (one-sided at a bound). The
/// variance is the unconstrained fit's, also for a parameter the fit left at a bound of the base grid: a fit on two
/// openings runs along a valley of nearly equivalent parameters to a bound, and its extrapolation is as uncertain
/// as the valley is long.
std::vector<double> Loop::prediction_variance(const Predict& pred, const std::vector<double>& x,
                                              const std::vector<size_t>& train, const std::vector<size_t>& test) const {
  std::vector<size_t> free;
  for (size_t k = 0; k < nk_; ++k)
    if (hi_[k] > lo_[k]) free.push_back(k);
  auto grad = [&](size_t i) {
    Eigen::VectorXd g(static_cast<Eigen::Index>(free.size()));
    for (size_t j = 0; j < free.size(); ++j) {
      const size_t k = free[j];
      std::vector<double> xp = x, xm = x;
      const double h = 1e-3 * (hi_[k] - lo_[k]);
      xp[k] = std::min(hi_[k], x[k] + h);
      xm[k] = std::max(lo_[k], x[k] - h);
      g(static_cast<Eigen::Index>(j)) = (pred(i, xp) - pred(i, xm)) / (xp[k] - xm[k]);
    }
    return g;
  };
  std::vector<double> var(test.size(), 0.0);
  if (free.empty()) return var;
  const auto nf = static_cast<Eigen::Index>(free.size());
  Eigen::MatrixXd fisher = Eigen::MatrixXd::Zero(nf, nf);
  for (size_t i : train) {
    const Eigen::VectorXd g = grad(i) / d_.data[i].sigma;
    fisher += g * g.transpose();
  }
  const Eigen::MatrixXd cov = fisher.completeOrthogonalDecomposition().pseudoInverse();
  for (size_t t = 0; t < test.size(); ++t) {
    const Eigen::VectorXd g = grad(test[t]);
    var[t] = g.dot(cov * g);
  }
  return var;
}

/// 6. Decision.
void Loop::decide() {
  const Verdict v = decide_cause(d_.candidates[static_cast<size_t>(d_.best_candidate)], d_.base_heldout_error,
                                 d_.base_confirmed_error, cfg_);
  d_.named_cause = v.named_cause;
  d_.finding = v.finding;
  if (v.finding == Finding::explained) d_.gain_pct = v.gain_pct;
  d_.verdict = v.text;
}

}  // namespace

Diagnosis diagnose(const DiagnoseInputs& in) { return Loop(in).run(); }

bool surrogate_cut(const CandidateResult& c, double base_surrogate, const DiagnoseConfig& cfg) {
  return c.penalised_error <= (1 - cfg.min_rel_gain_surrogate) * base_surrogate &&
         base_surrogate - c.penalised_error >= cfg.min_abs_gain_surrogate;
}

size_t candidate_to_test(const std::vector<CandidateResult>& candidates, const std::vector<size_t>& confirmed,
                         double base_surrogate, const DiagnoseConfig& cfg) {
  size_t best = confirmed.at(0);
  for (size_t c : confirmed)
    if (surrogate_cut(candidates[c], base_surrogate, cfg) &&
        (!surrogate_cut(candidates[best], base_surrogate, cfg) ||
         candidates[c].confirmed_error < candidates[best].confirmed_error))
      best = c;
  return best;
}

Verdict decide_cause(const CandidateResult& b, double e0, double e0c, const DiagnoseConfig& cfg) {
  const bool misfit = e0c >= cfg.min_base_error;
  const bool sur_gain = surrogate_cut(b, e0, cfg);
  const bool conf_gain = b.confirmed_error <= (1 - cfg.min_rel_gain) * e0c && e0c - b.confirmed_error >= cfg.min_abs_gain;
  Verdict v;
  char buf[600];
  if (misfit && sur_gain && conf_gain) {
    v.finding = Finding::explained;
    v.named_cause = b.candidate.name;
    v.gain_pct = 100 * (e0c - b.confirmed_error) / e0c;
    std::snprintf(buf, sizeof buf,
                  "%s: held-out error %.2f -> %.2f noise units (surrogate, penalised), %.2f -> %.2f in confirmation "
                  "runs: a cut of %.0f %%, beyond the noise (thresholds: base >= %.2f, cut >= %.0f %% and >= %.2f "
                  "units confirmed, >= %.0f %% and >= %.2f units in the surrogate).",
                  b.candidate.name.c_str(), e0, b.penalised_error, e0c, b.confirmed_error, v.gain_pct,
                  cfg.min_base_error, 100 * cfg.min_rel_gain, cfg.min_abs_gain, 100 * cfg.min_rel_gain_surrogate,
                  cfg.min_abs_gain_surrogate);
  } else {
    // A misfit no candidate removes is a finding of its own (unexplained): the cause lies outside the candidates.
    v.finding = misfit ? Finding::unexplained : Finding::consistent;
    v.named_cause = "none";
    std::string why;
    if (!misfit) why = "the base model's held-out error is within the noise";
    else if (!sur_gain) why = "unexplained misfit, no candidate lowers the penalised held-out error enough";
    else why = "unexplained misfit, the best candidate's gain was not confirmed by the confirmation runs";
    std::snprintf(buf, sizeof buf,
                  "none: %s (base %.2f surrogate / %.2f confirmed noise units; best candidate %s %.2f penalised / "
                  "%.2f confirmed; thresholds: base >= %.2f, cut >= %.0f %% and >= %.2f units confirmed, >= %.0f "
                  "%% and >= %.2f units in the surrogate).",
                  why.c_str(), e0, e0c, b.candidate.name.c_str(), b.penalised_error, b.confirmed_error,
                  cfg.min_base_error, 100 * cfg.min_rel_gain, cfg.min_abs_gain, 100 * cfg.min_rel_gain_surrogate,
                  cfg.min_abs_gain_surrogate);
  }
  v.text = buf;
  return v;
}

}  // namespace dd::calib
