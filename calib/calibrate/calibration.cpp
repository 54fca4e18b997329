// dem-calibrate's folder, plan and run loop (docs/calibrate.md). Each wave is an ordinary dem-sweep folder planned
// once (its manifest is never rewritten), so a resumed call skips every finished run and re-derives the same
// emulators and decisions from the same run files.
#include "calib/calibrate/calibration.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <ostream>
#include <random>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "calib/calibrate/calib_report.hpp"
#include "calib/errors.hpp"
#include "calib/surface/iso.hpp"
#include "calib/sweep/collect.hpp"
#include "calib/sweep/sampling.hpp"
#include "calib/table/text_out.hpp"

namespace dd::calib {

namespace fs = std::filesystem;

namespace {

std::string path_in(const std::string& dir, const std::string& name) { return (fs::path(dir) / name).string(); }
bool has_manifest(const std::string& d) { return fs::exists(path_in(d, "manifest.csv")); }

/// Seeds of the random streams, one per use, all derived from the file's seed.
std::uint64_t stream_seed(const CalibrationConfig& c, int wave, int use) {
  return fnv1a64("calibrate:" + std::to_string(c.seed) + ":" + std::to_string(wave) + ":" + std::to_string(use));
}

long nroy_want(const CalibrationConfig& c) { return std::max<long>(c.posterior_samples, 20L * c.points); }

}  // namespace

std::string wave_dir(const std::string& dir, int k) { return path_in(dir, "wave" + std::to_string(k)); }

int planned_waves(const std::string& dir) {
  int k = 0;
  while (has_manifest(wave_dir(dir, k + 1))) ++k;
  return k;
}

Assignment point_assignment(const CalibrationConfig& c, const std::vector<double>& u) {
  Assignment a;
  for (int j = 0; j < c.dim(); ++j) a[c.params[j].key] = value_text(c.params[j].value(std::clamp(u[j], 0.0, 1.0)));
  for (const auto& t : c.ties) a[t.key] = a.at(t.same_as);
  return a;
}

std::vector<PlannedRun> point_runs(const CalibrationConfig& c, const std::vector<std::vector<double>>& points,
                                   int replicates, const std::vector<std::int64_t>& seeds) {
  std::vector<PlannedRun> out;
  auto add = [&](const std::vector<double>& u, const std::string* seed) {
    for (double w : c.openings) {
      Assignment a = c.fixed;
      for (const auto& kv : point_assignment(c, u)) a[kv.first] = kv.second;
      a[kSlotKey] = value_text(w);
      if (seed) a[c.seed_key] = *seed;
      out.push_back({run_id_of(a), a});
    }
  };
  for (const auto& u : points) add(u, nullptr);
  for (int i = 0; i < std::min<int>(replicates, int(points.size())); ++i)
    for (auto s : seeds) {
      const std::string text = std::to_string(s);
      add(points[i], &text);
    }
  return out;
}

CalFolder load_folder(const std::string& dir) {
  const std::string cfg = path_in(dir, "calibration.toml");
  if (!fs::exists(cfg))
    throw InputError(dir, "not a calibration folder (run `dem-calibrate plan CONFIG --out DIR` first)");
  CalFolder f;
  f.dir = dir;
  f.config = read_calibration(cfg);
  f.measurements = read_measurements(f.config.measurements_file);
  f.targets = calibration_targets(f.config, f.measurements);
  return f;
}

namespace {

RunPoint run_point(const CalibrationConfig& c, const ManifestRow& row, const RunRecord& rec, int wave,
                   const std::string& file) {
  RunPoint p;
  p.wave = wave;
  p.run_id = row.run_id;
  p.record = rec;
  Assignment point = row.set;
  point.erase(kSlotKey);
  point.erase(c.seed_key);
  p.point_id = run_id_of(point);
  for (const auto& prm : c.params) {
    const auto it = row.set.find(prm.key);
    if (it == row.set.end()) throw InputError(file, "run " + row.run_id + " lacks parameter " + prm.key);
    p.u.push_back(prm.unit(std::strtod(it->second.c_str(), nullptr)));
  }
  const auto slot = row.set.find(kSlotKey);
  if (slot == row.set.end()) throw InputError(file, "run " + row.run_id + " lacks " + std::string(kSlotKey));
  p.slot_width_m = std::strtod(slot->second.c_str(), nullptr);
  return p;
}

void append_runs(const CalibrationConfig& c, const std::string& d, int wave, std::vector<RunPoint>& out) {
  const std::string results = path_in(d, "results.csv");
  if (!fs::exists(results)) return;
  const Manifest m = read_manifest(d);
  const auto recs = read_results_csv(results);
  if (recs.size() != m.rows.size()) throw InputError(results, "row count differs from manifest.csv");
  for (size_t i = 0; i < recs.size(); ++i) out.push_back(run_point(c, m.rows[i], recs[i], wave, results));
}

}  // namespace

std::vector<RunPoint> read_runs(const CalFolder& f, int upto, bool confirm) {
  std::vector<RunPoint> out;
  for (int k = 1; k <= upto; ++k) append_runs(f.config, wave_dir(f.dir, k), k, out);
  if (confirm) append_runs(f.config, path_in(f.dir, "confirm"), 0, out);
  return out;
}

// ---------------------------------------------------------------------------------------------------------- plan

namespace {

/// The calibration file as the folder keeps it: paths absolute (base case) or to the folder's copy (measurements).
std::string folder_config_text(const CalibrationConfig& c) {
  toml::table root = toml::parse_file(c.source);
  root.insert_or_assign("base_case", c.base_case);
  root.insert_or_assign("measurements", "measurements.toml");
  std::ostringstream os;
  os << "# Written by dem-calibrate plan from " << c.source << " (paths made absolute; measurements copied).\n"
     << root << "\n";
  return os.str();
}

std::string file_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

std::vector<std::vector<double>> first_wave_points(const CalibrationConfig& c) {
  const std::uint64_t s = stream_seed(c, 1, 0);
  return c.design == "sobol" ? sobol(c.first_points, c.dim(), s) : latin_hypercube(c.first_points, c.dim(), s);
}

/// Runs `solver CASE --set ... --check` and returns its exit code, its output in `text`.
int solver_check(const std::string& solver, const std::string& case_path, const Assignment& a, std::string& text) {
  std::vector<std::string> args = {solver, case_path};
  for (const auto& [k, v] : a) args.insert(args.end(), {"--set", k + "=" + v});
  args.push_back("--check");
  std::vector<char*> argv;
  for (auto& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);
  int fd[2];
  if (pipe(fd) != 0) throw RunError("cannot create a pipe for " + solver);
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(fd[1], 1);
    dup2(fd[1], 2);
    close(fd[0]);
    close(fd[1]);
    execv(argv[0], argv.data());
    _exit(127);
  }
  close(fd[1]);
  char buf[4096];
  for (ssize_t n; (n = read(fd[0], buf, sizeof buf)) > 0;) text.append(buf, size_t(n));
  close(fd[0]);
  int st = 0;
  if (pid < 0 || waitpid(pid, &st, 0) < 0) throw RunError("cannot run " + solver);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/// The solver's own check of every key a run sets (a case key dem-calibrate cannot know): the first run, and the
/// first replicate run (it adds the seed key). Throws InputError with the solver's message when it refuses one.
void check_settings(const std::string& solver, const CalibrationConfig& c, const std::vector<PlannedRun>& runs) {
  for (const PlannedRun* run : {&runs.front(), &runs.back()}) {
    std::string text;
    const int code = solver_check(solver, c.base_case, run->set, text);
    if (code == 2) throw InputError(c.source, "the solver refuses the settings of run " + run->run_id + ":\n" + text);
    if (code != 0) throw RunError(solver + " --check exited with " + std::to_string(code) + ":\n" + text);
  }
}

void plan(const CalibrateRequest& r, std::ostream& out) {
  const CalibrationConfig c = read_calibration(r.config, r.measurements);  // validates everything first
  const std::string cfg_text = folder_config_text(c);
  const std::string meas_text = file_text(c.measurements_file);
  const std::string cfg_path = path_in(r.dir, "calibration.toml");
  if (fs::exists(cfg_path)) {
    if (file_text(cfg_path) != cfg_text || file_text(path_in(r.dir, "measurements.toml")) != meas_text)
      throw InputError(r.dir, "holds a different calibration (remove it or choose another --out)");
    out << r.dir << " already planned; `dem-calibrate run " << r.dir << "` goes on\n";
    return;
  }
  const auto runs = point_runs(c, first_wave_points(c), c.replicate_points, c.replicate_seeds);
  if (!r.check_solver.empty()) check_settings(r.check_solver, c, runs);
  fs::create_directories(r.dir);
  write_text_atomic(path_in(r.dir, "measurements.toml"), meas_text);
  plan_rows(c.base_case, runs, wave_dir(r.dir, 1), "wave 1 of " + c.source);
  write_text_atomic(cfg_path, cfg_text);  // last: its presence means "planned"
  out << "wave 1: " << runs.size() << " runs (" << c.first_points << " points x " << c.openings.size()
      << " openings + " << c.replicate_points << " replicate points x " << c.replicate_seeds.size() << " seeds x "
      << c.openings.size() << " openings) in " << wave_dir(r.dir, 1) << "; budget " << c.budget_runs << " runs\n";
}

// ---------------------------------------------------------------------------------------------------- analysis

int budget_points(const CalibrationConfig& c, int used, long nroy_kept) {
  const int remaining = c.budget_runs - used - c.confirm_runs();
  int p = int(std::min<long>(c.points, nroy_kept));
  while (p > 0 && c.wave_runs(p, std::min(c.replicate_later_points, p)) > remaining) --p;
  return p;
}

void count_status(const std::vector<RunPoint>& runs, int wave, WaveAnalysis& a) {
  for (const auto& r : runs) {
    if (r.wave != wave) continue;
    ++a.runs;
    a.ok += r.record.status == RunStatus::ok;
    a.unstable += r.record.status == RunStatus::unstable;
    a.failed += r.record.status == RunStatus::failed;
  }
}

WaveAnalysis analyse_wave(const CalibrationConfig& c, const std::vector<RunPoint>& runs,
                          const std::vector<EmulatorSet>& sets, const WaveAnalysis* previous) {
  WaveAnalysis a;
  a.wave = int(sets.size());
  count_status(runs, a.wave, a);
  a.nroy = sample_nroy(sets, c, nroy_want(c), stream_seed(c, a.wave, 1));
  const double v_prev = previous ? previous->nroy.fraction() : 1.0;
  a.volume_change = v_prev > 0 ? std::abs(a.nroy.fraction() - v_prev) / v_prev : 0.0;
  a.var_ratios = variance_ratios(sets.back(), a.nroy.points, c);
  a.max_var_ratio = 0;
  for (double v : a.var_ratios)
    if (std::isfinite(v)) a.max_var_ratio = std::max(a.max_var_ratio, v);
  int used = 0;
  for (const auto& r : runs) used += r.wave >= 1 && r.wave <= a.wave;
  if (a.nroy.kept == 0) a.stop = "nroy_empty";
  else if (a.wave >= 2 && a.volume_change < c.stop_volume_change) a.stop = "nroy_volume_settled";
  else if (a.max_var_ratio < c.stop_variance_ratio) a.stop = "emulator_variance_small";
  else if (a.wave >= c.max_waves) a.stop = "max_waves";
  else if ((a.next_points = budget_points(c, used, a.nroy.kept)) < 1) a.stop = "budget";
  return a;
}

std::string analysis_text(const WaveAnalysis& a, const EmulatorSet& s) {
  toml::table t{{"wave", a.wave}, {"runs", a.runs}, {"ok", a.ok}, {"unstable", a.unstable}, {"failed", a.failed},
                {"nroy_fraction", a.nroy.fraction()}, {"nroy_drawn", a.nroy.drawn}, {"nroy_kept", a.nroy.kept},
                {"volume_change", a.volume_change}, {"max_variance_ratio", a.max_var_ratio}, {"stop", a.stop},
                {"next_points", a.next_points}};
  toml::array ems;
  for (size_t i = 0; i < s.ems.size(); ++i) {
    const Emulator& e = s.ems[i];
    toml::table et{{"name", e.target.name()}, {"n", e.n_train}, {"signal_sd", std::sqrt(e.gp.hyper().signal_var)},
                   {"seed_sd", std::sqrt(e.var_seed)}, {"seed_dof", e.seed_dof}, {"loo_rms", e.loo_rms},
                   {"loo_cover2", e.loo_cover2}, {"variance_ratio", a.var_ratios[i]}};
    toml::array len;
    for (double l : e.gp.hyper().length) len.push_back(l);
    et.insert("length", len);
    ems.push_back(et);
  }
  t.insert("emulator", ems);
  std::ostringstream os;
  os << "# dem-calibrate: analysis after wave " << a.wave << " (docs/calibrate.md)\n" << t << "\n";
  return os.str();
}

// --------------------------------------------------------------------------------------------------------- run

struct RunBudget {
  int left = -1;  ///< --max-runs still to start (-1: no limit)
};

int missing_runs(const Manifest& m) {
  int missing = 0;
  for (const auto& row : m.rows) missing += !run_file_usable(run_file(m.dir, row.run_id));
  return missing;
}

/// The folder's missing rows as a SLURM array: the script written, and with --submit waited for.
bool slurm_runs(const CalibrateRequest& r, const Manifest& m, std::ostream& out) {
  int missing = missing_runs(m);
  if (missing == 0) return true;
  SlurmOptions so = r.slurm_options;
  so.job_name = "dd-calib-" + fs::path(m.dir).filename().string();
  const std::string script = emit_slurm(m, so);
  if (!r.submit) {
    out << "pending: " << missing << " runs of " << m.dir << "; submit `sbatch " << script
        << "`, then call `dem-calibrate run " << r.dir << " --slurm` again\n";
    return false;
  }
  out << "sbatch --wait " << script << " (" << missing << " runs)\n" << std::flush;
  const pid_t pid = fork();
  if (pid == 0) {
    execlp("sbatch", "sbatch", "--wait", script.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  int st = 0;
  if (pid < 0 || waitpid(pid, &st, 0) < 0) throw RunError("cannot run sbatch for " + script);
  if ((missing = missing_runs(m)))
    throw RunError(m.dir + ": " + std::to_string(missing) + " runs have no run file after sbatch (logs in " + m.dir +
                   "/logs); calling run again resubmits them");
  return true;
}

/// The folder's missing rows by the local pool (run_sweep skips every usable run file); false when runs are left.
bool pool_runs(const CalibrateRequest& r, const Manifest& m, RunBudget& b, std::ostream& out) {
  RunOptions o = r.run;
  o.max_runs = b.left;
  const SweepSummary s = run_sweep(m, o);
  if (b.left >= 0) b.left -= s.ok + s.unstable + s.failed;
  if (s.failed) {
    std::string logs;
    for (const auto& row : m.rows)
      if (fs::exists(fail_file(m.dir, row.run_id))) logs += "\n  " + log_file(m.dir, row.run_id);
    throw RunError(m.dir + ": " + std::to_string(s.failed) +
                   " runs failed; calling run again retries them; logs:" + logs);
  }
  if (s.busy > 0) {
    out << s.busy << " runs of " << m.dir << " are being run by another runner; call run again when it is done\n";
    return false;
  }
  if (s.remaining > 0) {
    out << "stopped by --max-runs: " << s.remaining << " runs of " << m.dir << " not started; run again to go on\n";
    return false;
  }
  return true;
}

/// Runs and collects a folder; false when runs are left.
bool complete_folder(const CalibrateRequest& r, const CalFolder& f, const std::string& d, RunBudget& b,
                     std::ostream& out) {
  const Manifest m = read_manifest(d);
  if (!(r.slurm ? slurm_runs(r, m, out) : pool_runs(r, m, b, out))) return false;
  if (!fs::exists(path_in(d, "results.csv"))) collect_to_csv(m, f.config.angles);
  return true;
}

void plan_next_wave(const CalFolder& f, const WaveAnalysis& a, const std::vector<RunPoint>& runs) {
  std::vector<std::vector<double>> existing;
  std::set<std::string> seen;
  for (const auto& r : runs)
    if (seen.insert(r.point_id).second) existing.push_back(r.u);
  const Eigen::MatrixXd pool = a.nroy.points.topRows(std::min<long>(a.nroy.points.rows(), 20000));
  const auto pts = spread_points(pool, existing, a.next_points);
  const auto planned = point_runs(f.config, pts, std::min<int>(f.config.replicate_later_points, int(pts.size())),
                                  f.config.replicate_seeds);
  plan_rows(f.config.base_case, planned, wave_dir(f.dir, a.wave + 1), "wave " + std::to_string(a.wave + 1));
}

void plan_confirm(const CalFolder& f, const std::vector<double>& best_u) {
  std::vector<PlannedRun> runs;
  for (auto seed : f.config.confirm_seeds)
    for (double w : f.config.openings) {
      Assignment a = f.config.fixed;
      for (const auto& kv : point_assignment(f.config, best_u)) a[kv.first] = kv.second;
      a[kSlotKey] = value_text(w);
      a[f.config.seed_key] = std::to_string(seed);
      runs.push_back({run_id_of(a), a});
    }
  plan_rows(f.config.base_case, runs, path_in(f.dir, "confirm"), "confirmation runs");
}

std::string result_text(const CalFolder& f, const WaveAnalysis& last, const Posterior& p, int used) {
  toml::table best;
  for (const auto& [k, v] : point_assignment(f.config, p.best_u)) best.insert(k, std::strtod(v.c_str(), nullptr));
  toml::table t{{"stop", last.stop}, {"waves", last.wave}, {"runs", used}, {"nroy_fraction", last.nroy.fraction()},
                {"best_in_nroy", p.best_in_nroy}, {"best_implausibility", p.best_implausibility}};
  t.insert("best", best);
  std::ostringstream os;
  os << "# dem-calibrate: the calibration has stopped; `dem-calibrate report` writes the report\n" << t << "\n";
  return os.str();
}

Eigen::MatrixXd uniform_batch(const CalibrationConfig& c) {
  std::mt19937_64 rng(stream_seed(c, 0, 2));
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::MatrixXd U(c.candidates, c.dim());
  for (int q = 0; q < c.candidates; ++q)
    for (int j = 0; j < c.dim(); ++j) U(q, j) = u(rng);
  return U;
}

void run(const CalibrateRequest& r, std::ostream& out) {
  const CalFolder f = load_folder(r.dir);
  const CalibrationConfig& c = f.config;
  RunBudget budget{r.run.max_runs};
  std::vector<EmulatorSet> sets;
  std::vector<WaveAnalysis> analyses;
  for (int k = 1;; ++k) {
    if (!complete_folder(r, f, wave_dir(r.dir, k), budget, out)) return;
    const auto runs = read_runs(f, k);
    sets.push_back(fit_emulators(f.targets, runs, k, c));
    analyses.push_back(analyse_wave(c, runs, sets, analyses.empty() ? nullptr : &analyses.back()));
    const WaveAnalysis& a = analyses.back();
    write_text_atomic(path_in(wave_dir(r.dir, k), "analysis.toml"), analysis_text(a, sets.back()));
    out << "wave " << k << ": " << a.runs << " runs (" << a.unstable << " unstable, masked); NROY "
        << json_num(100 * a.nroy.fraction(), 4) << " % of the field; max emulator/other variance "
        << json_num(a.max_var_ratio, 3) << (a.stop.empty() ? "" : "; stop: " + a.stop) << "\n";
    if (!a.stop.empty()) break;
    if (!has_manifest(wave_dir(r.dir, k + 1))) plan_next_wave(f, a, runs);
  }
  const auto runs = read_runs(f, int(sets.size()));
  const Posterior p = posterior(sets, analyses.back().nroy, uniform_batch(c), c);
  if (!c.confirm_seeds.empty()) {
    if (!has_manifest(path_in(r.dir, "confirm"))) plan_confirm(f, p.best_u);
    if (!complete_folder(r, f, path_in(r.dir, "confirm"), budget, out)) return;
  }
  write_text_atomic(path_in(r.dir, "result.toml"), result_text(f, analyses.back(), p, int(runs.size())));
  out << "stopped after wave " << sets.size() << " (" << analyses.back().stop << "), " << runs.size()
      << " runs + " << c.confirm_runs() << " confirmation runs; best point:";
  for (const auto& [k, v] : point_assignment(c, p.best_u)) out << " " << k << "=" << v;
  out << "\nreport: dem-calibrate report " << r.dir << "\n";
}

// ------------------------------------------------------------------------------------------------------ target

std::vector<PlannedRun> truth_runs(const CalibrationConfig& c) {
  std::vector<PlannedRun> out;
  for (auto seed : c.truth.seeds)
    for (double w : c.openings) {
      Assignment a = c.fixed;
      for (const auto& [k, v] : c.truth.set) a[k] = value_text(v);
      for (const auto& t : c.ties) a[t.key] = a.at(t.same_as);
      a[kSlotKey] = value_text(w);
      a[c.seed_key] = std::to_string(seed);
      out.push_back({run_id_of(a), a});
    }
  return out;
}

/// One target of the synthetic file: mean, sample sd and count of the truth's runs, the template's relative band.
std::string target_line(const Target& tmpl, const std::vector<double>& v) {
  double mean = 0, ss = 0;
  for (double x : v) mean += x / double(v.size());
  for (double x : v) ss += (x - mean) * (x - mean);
  std::ostringstream o;
  o << key_of(tmpl.observable) << " = { mean = " << json_num(mean, 6);
  if (v.size() > 1) o << ", rep_std = " << json_num(std::sqrt(ss / double(v.size() - 1)), 4) << ", reps = " << v.size();
  if (tmpl.mean != 0) o << ", tol_rel = " << json_num(tmpl.half_width / std::abs(tmpl.mean), 4);
  if (!tmpl.use) o << ", use = false";
  o << " }\n";
  return o.str();
}

std::string target_text(const CalibrationConfig& c, const Measurements& tmpl, const std::vector<RunPoint>& runs) {
  std::ostringstream o;
  o << "# SYNTHETIC target made by `dem-calibrate target " << c.source << "` from its [truth]:";
  for (const auto& [k, v] : c.truth.set) o << " " << k << " = " << json_num(v, 8);
  o << "\n# Means over the truth's runs (one per seed), rep_std their sample sd; openings, observables, use flags and\n"
    << "# relative bands as in the template " << tmpl.source << ".\n\n[band]\nrel_tol = " << json_num(tmpl.rel_tol)
    << "\n";
  for (double w : c.openings)
    for (const auto& om : tmpl.openings) {
      if (std::abs(om.slot_width_m - w) > 1e-9) continue;
      int n = 0, arched = 0;
      for (const auto& r : runs)
        if (std::abs(r.slot_width_m - w) < 1e-9 && r.record.status == RunStatus::ok) ++n, arched += r.record.arching;
      o << "\n[[opening]]\nslot_width_m = " << value_text(w) << "\narched = " << (2 * arched > n ? "true" : "false")
        << "   # " << arched << " of " << n << " runs arched\n";
      for (const auto& t : om.targets) {
        std::vector<double> v;
        for (const auto& r : runs)
          if (std::abs(r.slot_width_m - w) < 1e-9 && r.record.status == RunStatus::ok)
            if (const double x = observable_value(r.record, t.observable); std::isfinite(x)) v.push_back(x);
        if (v.empty()) o << "# " << key_of(t.observable) << ": no run gave a value\n";
        else o << target_line(t, v);
      }
    }
  return o.str();
}

void target(const CalibrateRequest& r, std::ostream& out) {
  const CalibrationConfig c = read_calibration(r.config, r.measurements);
  if (!c.truth.given) throw InputError(c.source, "no [truth] table (set = { ... }, seeds = [...]) to make a target of");
  const auto planned = truth_runs(c);
  if (has_manifest(r.dir)) {
    const Manifest m = read_manifest(r.dir);
    bool same = m.rows.size() == planned.size();
    for (size_t i = 0; same && i < planned.size(); ++i) same = m.rows[i].run_id == planned[i].run_id;
    if (!same) throw InputError(r.dir, "holds the runs of another truth (remove it or choose another --out)");
  } else {
    plan_rows(c.base_case, planned, r.dir, "[truth] of " + c.source);
  }
  CalFolder f;
  f.dir = r.dir;
  f.config = c;
  RunBudget b{r.run.max_runs};
  if (!complete_folder(r, f, r.dir, b, out)) return;
  std::vector<RunPoint> runs;
  append_runs(c, r.dir, 1, runs);
  const std::string path = path_in(r.dir, "measurements.toml");
  write_text_atomic(path, target_text(c, read_measurements(c.measurements_file), runs));
  out << "synthetic measurements of the truth (" << runs.size() << " runs): " << path << "\n";
}

// ------------------------------------------------------------------------------------------------------ status

void status(const CalibrateRequest& r, std::ostream& out) {
  const CalFolder f = load_folder(r.dir);
  const int planned = planned_waves(r.dir);
  auto folder_line = [&](const std::string& d, const std::string& name) {
    const Manifest m = read_manifest(d);
    int done = 0, failed = 0;
    for (const auto& row : m.rows) {
      done += fs::exists(run_file(d, row.run_id));
      failed += fs::exists(fail_file(d, row.run_id));
    }
    out << name << ": " << done << "/" << m.rows.size() << " runs have a run file";
    if (failed) out << ", " << failed << " failed (retried by the next run)";
    const std::string an = path_in(d, "analysis.toml");
    if (fs::exists(an)) {
      const toml::table t = toml::parse_file(an);
      out << "; NROY " << json_num(100 * t["nroy_fraction"].value_or(0.0), 4) << " % ("
          << t["unstable"].value_or(0) << " unstable)";
      if (const auto s = t["stop"].value_or(std::string()); !s.empty()) out << "; stop: " << s;
    }
    out << "\n";
  };
  out << "calibration " << f.config.source << ": " << f.config.dim() << " parameters, " << f.targets.size()
      << " emulated targets, budget " << f.config.budget_runs << " runs\n";
  for (int k = 1; k <= planned; ++k) folder_line(wave_dir(r.dir, k), "wave " + std::to_string(k));
  if (has_manifest(path_in(r.dir, "confirm"))) folder_line(path_in(r.dir, "confirm"), "confirm");
  const std::string res = path_in(r.dir, "result.toml");
  if (fs::exists(res)) {
    const toml::table t = toml::parse_file(res);
    out << "finished: " << t["stop"].value_or(std::string()) << " after " << t["waves"].value_or(0) << " waves, "
        << t["runs"].value_or(0) << " runs; `dem-calibrate report " << r.dir << "`\n";
  } else {
    out << "next: dem-calibrate run " << r.dir << "\n";
  }
}

}  // namespace

// -------------------------------------------------------------------------------------------- report analysis

CalibrationState analyse_folder(const std::string& dir) {
  CalibrationState s;
  s.folder = load_folder(dir);
  const CalibrationConfig& c = s.folder.config;
  for (int k = 1; k <= planned_waves(dir); ++k) {
    if (!fs::exists(path_in(wave_dir(dir, k), "results.csv"))) break;
    s.runs = read_runs(s.folder, k);
    s.sets.push_back(fit_emulators(s.folder.targets, s.runs, k, c));
    s.waves.push_back(analyse_wave(c, s.runs, s.sets, s.waves.empty() ? nullptr : &s.waves.back()));
  }
  if (s.sets.empty()) throw InputError(dir, "no wave has been run and collected yet (`dem-calibrate run " + dir + "`)");
  s.uniform = uniform_batch(c);
  s.post = posterior(s.sets, s.waves.back().nroy, s.uniform, c);
  if (fs::exists(path_in(path_in(dir, "confirm"), "results.csv"))) {
    for (const auto& rp : read_runs(s.folder, 0, true)) s.confirm_runs.push_back(rp);
  }
  s.finished = fs::exists(path_in(dir, "result.toml"));
  return s;
}

void calibrate_main(const CalibrateRequest& r, std::ostream& out) {
  if (r.dir.empty()) throw InputError("", "no calibration folder given");
  if (r.verb == "plan") plan(r, out);
  else if (r.verb == "run") run(r, out);
  else if (r.verb == "status") status(r, out);
  else if (r.verb == "target") target(r, out);
  else if (r.verb == "report") {
    const CalibrationState s = analyse_folder(r.dir);
    const std::string d = r.report_dir.empty() ? path_in(r.dir, "report") : r.report_dir;
    write_calibration_report(s, d, r.plots);
    out << "report: " << path_in(d, "report.md") << ", " << path_in(d, "report.json") << "\n";
  } else {
    throw InputError("", "unknown verb '" + r.verb + "' (plan|run|status|report|target)");
  }
}

}  // namespace dd::calib
