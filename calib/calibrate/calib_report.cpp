// report.md and report.json of a calibration folder (docs/calibrate.md "Report").
#include "calib/calibrate/calib_report.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "calib/calibrate/calibration.hpp"
#include "calib/table/text_out.hpp"

namespace dd::calib {

namespace fs = std::filesystem;

namespace {

std::string num(double v, int prec = 4) { return std::isfinite(v) ? json_num(v, prec) : "n/a"; }

std::string value_of(const CalParameter& p, double u) { return num(p.value(std::clamp(u, 0.0, 1.0)), 4); }

int distinct_points(const std::vector<RunPoint>& runs, int wave) {
  std::set<std::string> ids;
  for (const auto& r : runs)
    if (r.wave == wave) ids.insert(r.point_id);
  return int(ids.size());
}

void waves_table(const CalibrationState& s, std::ostringstream& o) {
  o << "## Runs per wave\n\n| wave | points | runs | ok | unstable (masked) | failed | NROY after it | volume change |"
       " max emulator / other variance | stop |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& a : s.waves)
    o << "| " << a.wave << " | " << distinct_points(s.runs, a.wave) << " | " << a.runs << " | " << a.ok << " | "
      << a.unstable << " | " << a.failed << " | " << num(100 * a.nroy.fraction(), 3) << " % (" << a.nroy.kept << " of "
      << a.nroy.drawn << ") | " << num(100 * a.volume_change, 3) << " % | " << num(a.max_var_ratio, 3) << " | "
      << (a.stop.empty() ? "-" : a.stop) << " |\n";
  o << "\n";
}

void targets_table(const CalibrationState& s, std::ostringstream& o) {
  const EmulatorSet& last = s.sets.back();
  o << "## Targets and variances\n\nI = |z - E[f]| / sqrt(var_emulator + var_seed + var_measurement + var_model); "
       "cut-off " << num(s.folder.config.cutoff) << ", combined over the targets by the "
    << (s.folder.config.combine == Combine::max ? "maximum" : "second largest value") << ".\n\n"
    << "| target | measured | band +- | sd measurement | sd model | sd seed (dof) |\n|---|---|---|---|---|---|\n";
  for (const auto& e : last.ems) {
    const EmTarget& t = e.target;
    o << "| " << t.name() << " | " << (t.arching ? (t.z > 0.5 ? "arched" : "flowed") : num(t.z)) << " | "
      << (t.arching ? "P = 0.5" : num(t.half_width)) << " | "
      << num(t.arching ? s.folder.config.arching_sd : std::sqrt(t.var_meas)) << " | " << num(std::sqrt(t.var_model))
      << " | " << num(std::sqrt(e.var_seed)) << " (" << (e.seed_dof >= 2 ? std::to_string(e.seed_dof) : "estimated")
      << ") |\n";
  }
  for (const auto& sk : last.skipped) o << "\nNot emulated: " << sk << "\n";
  o << "\n";
}

void emulator_table(const CalibrationState& s, std::ostringstream& o) {
  const EmulatorSet& last = s.sets.back();
  o << "## Emulators (after wave " << last.wave << ")\n\nKernel " << to_string(s.folder.config.kernel) << ", "
    << to_string(s.folder.config.mean)
    << " mean (GLS), hyperparameters by maximum marginal likelihood; lengths in unit-cube units "
       "(parameter order as below). LOO: leave-one-out predictions; coverage = share of |z| <= 2 (nominal 95 %).\n\n"
    << "| target | runs | lengths | signal sd | nugget sd | LOO RMS | LOO coverage | max abs z |\n"
    << "|---|---|---|---|---|---|---|---|\n";
  for (const auto& e : last.ems) {
    std::string len;
    for (double l : e.gp.hyper().length) len += (len.empty() ? "" : ", ") + num(l, 3);
    o << "| " << e.target.name() << " | " << e.n_train << " | " << len << " | "
      << num(std::sqrt(e.gp.hyper().signal_var)) << " | " << num(std::sqrt(e.gp.hyper().nugget_var)) << " | "
      << num(e.loo_rms) << " | " << num(100 * e.loo_cover2, 3) << " % | " << num(e.loo_max_z, 3) << " |\n";
  }
  o << "\n![emulator diagnostics](emulators.png)\n\n";
}

void nroy_section(const CalibrationState& s, std::ostringstream& o) {
  const CalibrationConfig& c = s.folder.config;
  const NroySample& n = s.waves.back().nroy;
  o << "## NROY space\n\nVolume: **" << num(100 * n.fraction(), 3) << " %** of the field (" << n.kept << " of "
    << n.drawn << " uniform points in the unit cube, log axes in log space).\n\n"
    << "| parameter | range | scale | NROY min | NROY max | share of range |\n|---|---|---|---|---|---|\n";
  for (int j = 0; j < c.dim(); ++j) {
    const CalParameter& p = c.params[j];
    const double lo = n.kept ? n.points.col(j).minCoeff() : NAN, hi = n.kept ? n.points.col(j).maxCoeff() : NAN;
    o << "| " << p.key << " | [" << num(p.lo) << ", " << num(p.hi) << "] | " << (p.log ? "log" : "linear") << " | "
      << value_of(p, lo) << " | " << value_of(p, hi) << " | " << num(100 * (hi - lo), 3) << " % |\n";
  }
  o << "\nPairwise projections (lower left: density of the NROY sample; upper right: the least implausibility of a "
       "uniform sample behind each cell, grey above the cut-off; dots: runs, the wave's own in black, unstable in "
       "red; diagonal: the NROY sample's histogram):\n\n";
  for (const auto& a : s.waves) o << "![NROY after wave " << a.wave << "](nroy_wave" << a.wave << ".png)\n";
  o << "\n";
}

std::string verdict(double ratio) {
  return ratio < 0.5 ? "constrained" : ratio < 0.8 ? "weakly constrained" : "not constrained by the data";
}

void posterior_section(const CalibrationState& s, std::ostringstream& o) {
  const CalibrationConfig& c = s.folder.config;
  const Posterior& p = s.post;
  o << "## Best point and credible region\n\nBest point (maximum of the emulator likelihood, refined by BOBYQA): "
    << (p.best_in_nroy ? "inside" : "**outside**") << " NROY, implausibility " << num(p.best_implausibility, 3)
    << ". Posterior: uniform prior on the field, importance weights on the NROY sample, effective sample size "
    << num(p.ess, 4) << "; the credible region holds " << num(100 * c.credible, 3) << " % of the mass.\n\n"
    << "| parameter | best | posterior mean | " << num(50 * (1 - c.credible), 3) << " % | median | "
    << num(50 * (1 + c.credible), 3) << " % |\n|---|---|---|---|---|---|\n";
  for (int j = 0; j < c.dim(); ++j) {
    const CalParameter& q = c.params[j];
    const bool have = !p.mean_u.empty();
    o << "| " << q.key << " | " << value_of(q, p.best_u[j]) << " | " << (have ? value_of(q, p.mean_u[j]) : "n/a")
      << " | " << (have ? value_of(q, p.q_lo_u[j]) : "n/a") << " | " << (have ? value_of(q, p.q_mid_u[j]) : "n/a")
      << " | " << (have ? value_of(q, p.q_hi_u[j]) : "n/a") << " |\n";
  }
  o << "\n## Identifiability\n\nPrincipal axes of the posterior sample in unit-cube coordinates; ratio = sd along the "
       "axis / sd of the uniform prior (0.289). A ratio near 1 is a direction the data do not constrain.\n\n| axis |";
  for (const auto& q : c.params) o << " " << q.name() << " |";
  o << " sd ratio | verdict | NROY sd ratio |\n|---|";
  for (int j = 0; j < c.dim(); ++j) o << "---|";
  o << "---|---|---|\n";
  for (size_t k = 0; k < p.axes.size(); ++k) {
    o << "| " << k + 1 << " |";
    for (double v : p.axes[k].direction) o << " " << num(v, 2) << " |";
    o << " " << num(p.axes[k].ratio, 3) << " | " << verdict(p.axes[k].ratio) << " | "
      << (k < p.nroy_axes.size() ? num(p.nroy_axes[k].ratio, 3) : "n/a") << " |\n";
  }
  o << "\n";
}

Eigen::VectorXd unit_of(const CalibrationConfig& c, const std::map<std::string, double>& set) {
  Eigen::VectorXd u(c.dim());
  for (int j = 0; j < c.dim(); ++j) u[j] = c.params[j].unit(set.at(c.params[j].key));
  return u;
}

void checks_section(const CalibrationState& s, std::ostringstream& o) {
  const CalibrationConfig& c = s.folder.config;
  if (c.checks.empty()) return;
  o << "## Check points\n\n| point | values | implausibility (all waves) | largest target, last emulators | in NROY |"
       " in credible region |\n|---|---|---|---|---|---|\n";
  for (const auto& cp : c.checks) {
    const Eigen::VectorXd u = unit_of(c, cp.set);
    const double I = nroy_implausibility(s.sets, u.transpose(), c)[0];
    Eigen::MatrixXd per;
    Eigen::VectorXd comb;
    implausibility_many(s.sets.back(), u.transpose(), c, &per, comb);
    int worst = 0;
    per.row(0).maxCoeff(&worst);
    std::string vals;
    for (const auto& [k, v] : cp.set) vals += (vals.empty() ? "" : ", ") + k + " = " + num(v);
    o << "| " << cp.name << " | " << vals << " | " << num(I, 3) << " | " << s.sets.back().ems[worst].target.name()
      << " (" << num(per(0, worst), 3) << ") | " << (I <= c.cutoff ? "yes" : "no") << " | "
      << (in_credible_region(s.post, s.sets, u, c) ? "yes" : "no") << " |\n";
  }
  o << "\n";
}

void masked_section(const CalibrationState& s, std::ostringstream& o) {
  const CalibrationConfig& c = s.folder.config;
  std::vector<const RunPoint*> bad;
  for (const auto& r : s.runs)
    if (r.record.status != RunStatus::ok) bad.push_back(&r);
  o << "## Masked runs\n\n";
  if (bad.empty()) {
    o << "None: every run was ok.\n\n";
    return;
  }
  o << bad.size() << " runs were masked (not fitted):\n\n| wave | run | status | opening |";
  for (const auto& p : c.params) o << " " << p.name() << " |";
  o << " message |\n|---|---|---|---|";
  for (int j = 0; j < c.dim(); ++j) o << "---|";
  o << "---|\n";
  std::vector<double> lo(c.dim(), 1), hi(c.dim(), 0);
  for (const RunPoint* r : bad) {
    o << "| " << r->wave << " | " << r->run_id << " | " << to_string(r->record.status) << " | " << num(r->slot_width_m)
      << " |";
    for (int j = 0; j < c.dim(); ++j) {
      o << " " << value_of(c.params[j], r->u[j]) << " |";
      lo[j] = std::min(lo[j], r->u[j]);
      hi[j] = std::max(hi[j], r->u[j]);
    }
    o << " " << r->record.message << " |\n";
  }
  o << "\nRegion that produced them (bounding box):";
  for (int j = 0; j < c.dim(); ++j)
    o << " " << c.params[j].name() << " [" << value_of(c.params[j], lo[j]) << ", " << value_of(c.params[j], hi[j])
      << "]";
  o << "\n\n";
}

/// Confirmation runs of one target: mean and sd over the seeds, and how many.
void confirm_stats(const CalibrationState& s, const EmTarget& t, double& mean, double& sd, int& n) {
  std::vector<double> v;
  for (const auto& r : s.confirm_runs)
    if (double x = target_value(r, t); std::isfinite(x)) v.push_back(x);
  n = int(v.size());
  mean = sd = NAN;
  if (v.empty()) return;
  mean = 0;
  for (double x : v) mean += x / n;
  double ss = 0;
  for (double x : v) ss += (x - mean) * (x - mean);
  sd = n > 1 ? std::sqrt(ss / (n - 1)) : NAN;
}

void confirm_section(const CalibrationState& s, std::ostringstream& o) {
  o << "## Confirmation runs\n\n";
  if (s.confirm_runs.empty()) {
    o << "Not run yet (or `confirm.seeds` is empty).\n\n";
    return;
  }
  const Eigen::VectorXd bu = Eigen::Map<const Eigen::VectorXd>(s.post.best_u.data(), long(s.post.best_u.size()));
  o << "The best point at every opening, " << s.folder.config.confirm_seeds.size()
    << " seed(s). Arching rows: share of the runs that arched.\n\n"
    << "| target | measured | band | emulator (+- 2 sd) | simulated mean | sd | runs | in band |\n"
    << "|---|---|---|---|---|---|---|---|\n";
  for (const auto& e : s.sets.back().ems) {
    const GpPrediction g = e.gp.predict(bu);
    double mean, sd;
    int n;
    confirm_stats(s, e.target, mean, sd, n);
    const EmTarget& t = e.target;
    const bool in = t.arching ? ((mean >= 0.5) == (t.z > 0.5)) : std::abs(mean - t.z) <= t.half_width;
    o << "| " << t.name() << " | " << (t.arching ? (t.z > 0.5 ? "arched" : "flowed") : num(t.z)) << " | "
      << (t.arching ? "-" : "+-" + num(t.half_width)) << " | " << num(g.mean) << " +- " << num(2 * std::sqrt(g.var))
      << " | " << num(mean) << " | " << num(sd) << " | " << n << " | " << (n ? (in ? "yes" : "**no**") : "n/a")
      << " |\n";
  }
  o << "\n";
}

std::string markdown(const CalibrationState& s, const std::vector<std::string>& overlaps, const std::string& why_not) {
  const CalibrationConfig& c = s.folder.config;
  std::ostringstream o;
  int confirm = int(s.confirm_runs.size());
  o << "# Calibration report (dem-calibrate)\n\nCalibration file: `" << c.source << "`; measurements: `"
    << s.folder.measurements.source << "`; base case: `" << c.base_case << "`.\n\n"
    << "Status: **" << (s.finished ? "finished" : "in progress") << "**"
    << (s.waves.back().stop.empty() ? "" : ", stopped by " + s.waves.back().stop) << "; " << s.waves.size()
    << " waves analysed, " << s.runs.size() << " runs + " << confirm << " confirmation runs (budget "
    << c.budget_runs << ").\n\n";
  waves_table(s, o);
  targets_table(s, o);
  nroy_section(s, o);
  posterior_section(s, o);
  checks_section(s, o);
  confirm_section(s, o);
  emulator_table(s, o);
  masked_section(s, o);
  o << "## Bands at CED slices (from the emulators)\n\n";
  if (overlaps.empty()) o << (why_not.empty() ? "No figures (--no-plots)." : why_not) << "\n";
  for (const auto& st : overlaps) o << "![" << st << "](" << st << ".png)\n";
  return o.str();
}

std::string json(const CalibrationState& s) {
  const CalibrationConfig& c = s.folder.config;
  std::ostringstream o;
  o << "{\n  \"format\": \"drawdown-dem-calibration-report\",\n  \"finished\": " << (s.finished ? "true" : "false")
    << ",\n  \"stop\": " << json_quote(s.waves.back().stop) << ",\n  \"runs\": " << s.runs.size()
    << ",\n  \"confirm_runs\": " << s.confirm_runs.size() << ",\n  \"waves\": [";
  for (size_t k = 0; k < s.waves.size(); ++k) {
    const auto& a = s.waves[k];
    o << (k ? ", " : "") << "{\"wave\": " << a.wave << ", \"runs\": " << a.runs << ", \"unstable\": " << a.unstable
      << ", \"nroy_fraction\": " << json_num(a.nroy.fraction()) << ", \"max_variance_ratio\": "
      << json_num(a.max_var_ratio) << ", \"stop\": " << json_quote(a.stop) << "}";
  }
  o << "],\n  \"parameters\": [";
  const NroySample& n = s.waves.back().nroy;
  for (int j = 0; j < c.dim(); ++j) {
    const CalParameter& p = c.params[j];
    auto val = [&](const std::vector<double>& v) { return v.empty() ? "null" : json_num(p.value(v[j])); };
    o << (j ? ", " : "") << "{\"key\": " << json_quote(p.key) << ", \"best\": " << json_num(p.value(s.post.best_u[j]))
      << ", \"mean\": " << val(s.post.mean_u) << ", \"q_lo\": " << val(s.post.q_lo_u) << ", \"q_hi\": "
      << val(s.post.q_hi_u) << ", \"nroy_min\": " << (n.kept ? json_num(p.value(n.points.col(j).minCoeff())) : "null")
      << ", \"nroy_max\": " << (n.kept ? json_num(p.value(n.points.col(j).maxCoeff())) : "null") << "}";
  }
  o << "],\n  \"best_in_nroy\": " << (s.post.best_in_nroy ? "true" : "false") << ",\n  \"nroy_fraction\": "
    << json_num(n.fraction()) << ",\n  \"ess\": " << json_num(s.post.ess) << ",\n  \"checks\": [";
  for (size_t k = 0; k < c.checks.size(); ++k) {
    const Eigen::VectorXd u = unit_of(c, c.checks[k].set);
    const double I = nroy_implausibility(s.sets, u.transpose(), c)[0];
    o << (k ? ", " : "") << "{\"name\": " << json_quote(c.checks[k].name) << ", \"implausibility\": " << json_num(I)
      << ", \"in_nroy\": " << (I <= c.cutoff ? "true" : "false") << ", \"in_credible\": "
      << (in_credible_region(s.post, s.sets, u, c) ? "true" : "false") << "}";
  }
  o << "]\n}\n";
  return o.str();
}

}  // namespace

void write_calibration_report(const CalibrationState& s, const std::string& dir, bool plots) {
  fs::create_directories(dir);
  std::vector<std::string> overlaps;
  std::string why_not;
  if (plots) {
    plot_nroy_projections(s, dir);
    plot_emulator_diagnostics(s, dir);
    overlaps = plot_band_overlaps(s, dir, why_not);
  }
  write_text_atomic((fs::path(dir) / "report.json").string(), json(s));
  write_text_atomic((fs::path(dir) / "report.md").string(), markdown(s, overlaps, why_not));
}

}  // namespace dd::calib
