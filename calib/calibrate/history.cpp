#include "calib/calibrate/history.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <random>

#include "calib/errors.hpp"
#include "calib/surface/iso.hpp"
#include "calib/sweep/design.hpp"

namespace dd::calib {

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
bool same_slot(double a, double b) { return std::abs(a - b) < 1e-9; }

/// Rows per block when predicting many points: bounds the k(x_i, u) block at n x 4096 doubles.
constexpr int kBlock = 4096;

}  // namespace

std::string EmTarget::name() const {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s@%g", arching ? "arching" : key_of(observable), slot_width_m);
  return buf;
}

std::vector<EmTarget> calibration_targets(const CalibrationConfig& c, const Measurements& m) {
  std::vector<EmTarget> out;
  for (double w : c.openings)
    for (const auto& om : m.openings) {
      if (!same_slot(om.slot_width_m, w)) continue;
      for (const auto& t : om.targets) {
        if (!t.use || std::find(c.observables.begin(), c.observables.end(), t.observable) == c.observables.end())
          continue;
        EmTarget e;
        e.slot_width_m = w;
        e.observable = t.observable;
        e.z = t.mean;
        e.half_width = t.half_width;
        e.var_meas = std::isfinite(t.rep_std) && t.reps > 0 ? t.rep_std * t.rep_std / t.reps : 0.0;
        const double band_sd = t.half_width / c.band_sigmas, model_sd = c.model_rel * std::abs(t.mean);
        e.var_model = std::max(0.0, band_sd * band_sd - e.var_meas) + model_sd * model_sd;
        out.push_back(e);
      }
    }
  if (c.arching)
    for (double w : c.openings)
      for (const auto& om : m.openings)
        if (same_slot(om.slot_width_m, w)) {
          EmTarget e;
          e.slot_width_m = w;
          e.arching = true;
          e.z = om.arched ? 1.0 : 0.0;
          e.half_width = 0.5;
          e.var_meas = c.arching_sd * c.arching_sd;
          out.push_back(e);
        }
  return out;
}

double target_value(const RunPoint& r, const EmTarget& t) {
  if (r.record.status != RunStatus::ok || !same_slot(r.slot_width_m, t.slot_width_m)) return kNan;
  if (t.arching) return r.record.arching ? 1.0 : 0.0;
  const double v = observable_value(r.record, t.observable);
  return std::isfinite(v) ? v : kNan;
}

void pooled_seed_variance(const std::vector<RunPoint>& runs, const EmTarget& t, double& var, int& dof) {
  std::map<std::string, std::vector<double>> groups;
  for (const auto& r : runs) {
    const double v = target_value(r, t);
    if (std::isfinite(v)) groups[r.point_id].push_back(v);
  }
  double ss = 0;
  dof = 0;
  for (const auto& [id, g] : groups) {
    if (g.size() < 2) continue;
    double mean = 0;
    for (double v : g) mean += v / double(g.size());
    for (double v : g) ss += (v - mean) * (v - mean);
    dof += int(g.size()) - 1;
  }
  var = dof > 0 ? ss / dof : 0.0;
}

namespace {

Emulator fit_one(const EmTarget& t, const std::vector<RunPoint>& runs, const CalibrationConfig& c) {
  std::vector<const RunPoint*> use;
  for (const auto& r : runs)
    if (std::isfinite(target_value(r, t))) use.push_back(&r);
  Emulator e;
  e.target = t;
  e.n_train = int(use.size());
  Eigen::MatrixXd X(use.size(), c.dim());
  Eigen::VectorXd y(use.size());
  for (size_t i = 0; i < use.size(); ++i) {
    for (int j = 0; j < c.dim(); ++j) X(i, j) = use[i]->u[j];
    y[i] = target_value(*use[i], t);
    e.y.push_back(y[i]);
  }
  pooled_seed_variance(runs, t, e.var_seed, e.seed_dof);
  GpFitOptions o;
  o.kernel = c.kernel;
  o.mean = c.mean == GpMean::linear && e.n_train > c.dim() + 2 ? GpMean::linear : GpMean::constant;
  o.restarts = c.restarts;
  o.seed = c.seed ^ fnv1a64(t.name());
  // An arching indicator is a probability: keep its prior sd at least 0.2 and its lengths within the cube, so
  // all-equal data (nothing arched yet) rule out only the neighbourhood of the runs, not the whole field.
  if (t.arching) {
    o.signal_var_min = 0.04;
    o.length_max = 1.0;
  }
  // Two or more replicate degrees of freedom fix the nugget at the seed scatter; fewer leave it to the likelihood.
  if (e.seed_dof >= 2) o.nugget_var = e.var_seed;
  e.gp = Gp::fit_ml(X, y, o);
  if (e.seed_dof < 2) e.var_seed = e.gp.hyper().nugget_var;
  e.loo = e.gp.loo();
  double ss = 0;
  int cover = 0;
  for (size_t i = 0; i < e.y.size(); ++i) {
    ss += (e.y[i] - e.loo.mean[i]) * (e.y[i] - e.loo.mean[i]);
    cover += std::abs(e.loo.z[i]) <= 2.0;
    e.loo_max_z = std::max(e.loo_max_z, std::abs(e.loo.z[i]));
  }
  e.loo_rms = std::sqrt(ss / double(e.y.size()));
  e.loo_cover2 = double(cover) / double(e.y.size());
  return e;
}

}  // namespace

EmulatorSet fit_emulators(const std::vector<EmTarget>& targets, const std::vector<RunPoint>& all, int upto,
                          const CalibrationConfig& c) {
  std::vector<RunPoint> runs;
  for (const auto& r : all)
    if (r.wave >= 1 && r.wave <= upto) runs.push_back(r);
  EmulatorSet s;
  s.wave = upto;
  for (const auto& t : targets) {
    int n = 0;
    for (const auto& r : runs) n += std::isfinite(target_value(r, t));
    if (n < 3) {
      s.skipped.push_back(t.name() + ": " + std::to_string(n) + " usable runs (at least 3 needed)");
      continue;
    }
    s.ems.push_back(fit_one(t, runs, c));
  }
  if (s.ems.empty())
    throw RunError("wave " + std::to_string(upto) + ": no target has 3 usable runs; nothing to emulate");
  return s;
}

double implausibility(const Emulator& e, double mean, double var, double arching_sd) {
  const EmTarget& t = e.target;
  if (t.arching) {
    const double wrong_side = t.z > 0.5 ? 0.5 - mean : mean - 0.5;
    return std::max(0.0, wrong_side) / std::sqrt(var + e.var_seed + arching_sd * arching_sd);
  }
  return std::abs(t.z - mean) / std::sqrt(var + e.var_seed + t.var_meas + t.var_model);
}

void implausibility_many(const EmulatorSet& s, const Eigen::MatrixXd& U, const CalibrationConfig& c,
                         Eigen::MatrixXd* per_target, Eigen::VectorXd& combined) {
  const int m = int(U.rows()), k = int(s.ems.size());
  Eigen::MatrixXd I(m, k);
  for (int e = 0; e < k; ++e)
    for (int r0 = 0; r0 < m; r0 += kBlock) {
      const int nr = std::min(kBlock, m - r0);
      Eigen::VectorXd mean, var;
      s.ems[e].gp.predict_many(U.middleRows(r0, nr), mean, var);
      for (int q = 0; q < nr; ++q) I(r0 + q, e) = implausibility(s.ems[e], mean[q], var[q], c.arching_sd);
    }
  combined.resize(m);
  for (int q = 0; q < m; ++q) {
    double first = 0, second = 0;
    for (int e = 0; e < k; ++e) {
      const double v = I(q, e);
      if (v > first) second = first, first = v;
      else if (v > second) second = v;
    }
    combined[q] = c.combine == Combine::second_max && k >= 2 ? second : first;
  }
  if (per_target) *per_target = std::move(I);
}

Eigen::VectorXd nroy_implausibility(const std::vector<EmulatorSet>& waves, const Eigen::MatrixXd& U,
                                    const CalibrationConfig& c) {
  Eigen::VectorXd total = Eigen::VectorXd::Zero(U.rows());
  std::vector<int> alive(U.rows());
  for (int q = 0; q < int(U.rows()); ++q) alive[q] = q;
  for (const auto& w : waves) {
    if (alive.empty()) break;
    Eigen::MatrixXd sub(alive.size(), U.cols());
    for (size_t q = 0; q < alive.size(); ++q) sub.row(q) = U.row(alive[q]);
    Eigen::VectorXd comb;
    implausibility_many(w, sub, c, nullptr, comb);
    std::vector<int> next;
    for (size_t q = 0; q < alive.size(); ++q) {
      total[alive[q]] = std::max(total[alive[q]], comb[q]);
      if (comb[q] <= c.cutoff) next.push_back(alive[q]);
    }
    alive.swap(next);
  }
  return total;
}

NroySample sample_nroy(const std::vector<EmulatorSet>& waves, const CalibrationConfig& c, long want,
                       std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  NroySample s;
  std::vector<Eigen::VectorXd> kept;
  for (int b = 0; b < c.max_batches && s.kept < want; ++b) {
    Eigen::MatrixXd U(c.candidates, c.dim());
    for (int q = 0; q < c.candidates; ++q)
      for (int j = 0; j < c.dim(); ++j) U(q, j) = u(rng);
    const Eigen::VectorXd I = nroy_implausibility(waves, U, c);
    for (int q = 0; q < c.candidates; ++q)
      if (I[q] <= c.cutoff) kept.push_back(U.row(q).transpose());
    s.drawn += c.candidates;
    s.kept = long(kept.size());
  }
  s.points.resize(long(kept.size()), c.dim());
  for (size_t q = 0; q < kept.size(); ++q) s.points.row(q) = kept[q].transpose();
  return s;
}

std::vector<std::vector<double>> spread_points(const Eigen::MatrixXd& pool,
                                               const std::vector<std::vector<double>>& existing, int n) {
  const int m = int(pool.rows()), d = int(pool.cols());
  auto dist2 = [&](int q, const double* p) {
    double s = 0;
    for (int j = 0; j < d; ++j) s += (pool(q, j) - p[j]) * (pool(q, j) - p[j]);
    return s;
  };
  std::vector<double> mind(m, std::numeric_limits<double>::infinity());
  for (const auto& e : existing)
    for (int q = 0; q < m; ++q) mind[q] = std::min(mind[q], dist2(q, e.data()));
  std::vector<std::vector<double>> out;
  for (int k = 0; k < std::min(n, m); ++k) {
    const int best = int(std::max_element(mind.begin(), mind.end()) - mind.begin());
    std::vector<double> p(d);
    for (int j = 0; j < d; ++j) p[j] = pool(best, j);
    out.push_back(p);
    for (int q = 0; q < m; ++q) mind[q] = std::min(mind[q], dist2(q, p.data()));
  }
  return out;
}

std::vector<double> variance_ratios(const EmulatorSet& s, const Eigen::MatrixXd& nroy, const CalibrationConfig& c) {
  std::vector<double> out;
  const int m = int(std::min<long>(nroy.rows(), 2000));
  for (const auto& e : s.ems) {
    if (m == 0) {
      out.push_back(kNan);
      continue;
    }
    Eigen::VectorXd mean, var;
    e.gp.predict_many(nroy.topRows(m), mean, var);
    const double other =
        e.var_seed + (e.target.arching ? c.arching_sd * c.arching_sd : e.target.var_meas + e.target.var_model);
    out.push_back(var.mean() / other);
  }
  return out;
}

}  // namespace dd::calib
