// dem-sweep: plan, run (resumable, local processes or SLURM array) and collect a parameter sweep
// (docs/calibration.md).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>

#include "calib/errors.hpp"
#include "calib/sweep/bounds_sweep.hpp"
#include "calib/sweep/collect.hpp"
#include "calib/sweep/design.hpp"
#include "calib/sweep/manifest.hpp"
#include "calib/sweep/runner.hpp"
#include "calib/sweep/slurm.hpp"

namespace {

using namespace dd::calib;

struct Options {
  std::string design, dir, solver;
  int procs = 1, threads = 1, max_runs = -1, index = -1, max_parallel = 0;
  std::string partition, time_limit = "04:00:00";
  bool quiet = false;
  std::vector<double> wide;
  double ced_min = 1e4, ced_max = 1e7, rel_tol = 0.05;
  AngleOptions angles;
};

std::string exe_path() {
  std::error_code ec;
  const auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? "dem-sweep" : p.string();
}

RunOptions run_options(const Options& o) {
  RunOptions r;
  r.solver = o.solver.empty() ? default_solver_path() : o.solver;
  r.procs = o.procs;
  r.threads = o.threads;
  r.max_runs = o.max_runs;
  r.progress = !o.quiet;
  if (!std::filesystem::exists(r.solver)) throw InputError(r.solver, "solver not found (use --solver)");
  return r;
}

int cmd_plan(const Options& o) {
  const Manifest m = plan(read_design(o.design), o.dir);
  std::printf("%zu runs planned in %s/manifest.csv\n", m.rows.size(), o.dir.c_str());
  return dd::kExitOk;
}

/// Exit 1 when a run failed (its row is marked failed); unstable runs count as done.
int cmd_run(const Options& o) {
  const SweepSummary s = run_sweep(read_manifest(o.dir), run_options(o));
  std::printf("%d/%d runs have a run file; this invocation: %d ok, %d unstable, %d failed; %d not started\n",
              s.skipped + s.ok + s.unstable, s.total, s.ok, s.unstable, s.failed, s.remaining);
  if (s.busy) std::printf("%d runs left to another runner (their rows were locked)\n", s.busy);
  return s.failed ? dd::kExitRunFailed : dd::kExitOk;
}

int cmd_run_one(const Options& o) {
  const Manifest m = read_manifest(o.dir);
  if (o.index < 0 || o.index >= static_cast<int>(m.rows.size()))
    throw InputError(o.dir, "--index " + std::to_string(o.index) + " outside 0.." + std::to_string(m.rows.size() - 1));
  const auto& row = m.rows[o.index];
  if (run_file_usable(run_file(m.dir, row.run_id))) return dd::kExitOk;
  const RowOutcome out = run_row(m, row, run_options(o));
  const bool done = out == RowOutcome::ok || out == RowOutcome::unstable || out == RowOutcome::skipped;
  return done ? dd::kExitOk : dd::kExitRunFailed;
}

int cmd_emit_slurm(const Options& o) {
  SlurmOptions so;
  so.sweep_exe = exe_path();
  so.solver = std::filesystem::absolute(run_options(o).solver).string();
  so.threads = o.threads;
  so.max_parallel = o.max_parallel;
  so.partition = o.partition;
  so.time_limit = o.time_limit;
  std::printf("%s\n", emit_slurm(read_manifest(o.dir), so).c_str());
  return dd::kExitOk;
}

int cmd_bounds(const Options& o) {
  BoundsOptions bo;
  bo.dir = o.dir;
  bo.wide_openings = o.wide;
  bo.ced_min_j_m3 = o.ced_min;
  bo.ced_max_j_m3 = o.ced_max;
  bo.rel_tol = o.rel_tol;
  bo.run = run_options(o);
  bo.run.progress = false;
  const BoundsResult r = run_ced_bounds(read_design(o.design), bo);
  std::printf("field mu_pp [%g, %g] x mu_r [%g, %g]; %d evaluations, %d new solver runs (log: %s/bounds.csv)\n",
              r.field.x0, r.field.x1, r.field.y0, r.field.y1, r.bounds.evaluations, r.solver_runs, o.dir.c_str());
  std::printf("lower_ced_j_m3 = %.6g   # below: every corner flows at every wide opening\n", r.bounds.lower_j_m3);
  std::printf("upper_ced_j_m3 = %.6g   # above: the lowest-friction corner arches at every wide opening\n",
              r.bounds.upper_j_m3);
  return dd::kExitOk;
}

int cmd_collect(const Options& o) {
  const auto rows = collect_to_csv(read_manifest(o.dir), o.angles);
  size_t ok = 0;
  for (const auto& r : rows) ok += r.status == RunStatus::ok;
  std::printf("%zu rows (%zu ok) in %s/results.csv\n", rows.size(), ok, o.dir.c_str());
  return dd::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dem-sweep: plan, run and collect DEM parameter sweeps"};
  app.require_subcommand(1);
  Options o;
  auto* plan_cmd = app.add_subcommand("plan", "expand a design file into DIR/manifest.csv");
  plan_cmd->add_option("design", o.design, "design file (TOML)")->required();
  plan_cmd->add_option("--out", o.dir, "sweep folder")->required();
  auto* run_cmd = app.add_subcommand("run", "run every row without a run file (resumable)");
  run_cmd->add_option("dir", o.dir, "sweep folder")->required();
  run_cmd->add_option("-P,--procs", o.procs, "concurrent runs")->check(CLI::PositiveNumber);
  run_cmd->add_option("--max-runs", o.max_runs, "start at most N runs, then stop");
  run_cmd->add_flag("--quiet", o.quiet, "no progress lines");
  auto* one_cmd = app.add_subcommand("run-one", "run manifest row --index (for SLURM array tasks)");
  one_cmd->add_option("dir", o.dir, "sweep folder")->required();
  one_cmd->add_option("--index", o.index, "manifest row")->required();
  auto* slurm_cmd = app.add_subcommand("emit-slurm", "write DIR/sweep.sbatch (array job, one task per row)");
  slurm_cmd->add_option("dir", o.dir, "sweep folder")->required();
  slurm_cmd->add_option("--max-parallel", o.max_parallel, "array throttle (%N)");
  slurm_cmd->add_option("--partition", o.partition, "SLURM partition");
  slurm_cmd->add_option("--time", o.time_limit, "time limit per task");
  auto* collect_cmd = app.add_subcommand("collect", "build DIR/results.csv from the run files");
  collect_cmd->add_option("dir", o.dir, "sweep folder")->required();
  collect_cmd->add_option("--band-width", o.angles.band_width_diameters,
                          "angle profiles: band width, particle diameters (0.5 for small rigs)")->capture_default_str();
  collect_cmd->add_option("--slice", o.angles.slice_thickness_diameters,
                          "angle profiles: depth slice thickness, particle diameters")->capture_default_str();
  collect_cmd->add_option("--max-speed", o.angles.max_speed_m_s,
                          "angle profiles: leave out particles faster than this, m/s (inf = off)")->capture_default_str();
  auto* bounds_cmd = app.add_subcommand("bounds", "bisect CED at the corners of the mu_pp x mu_r field (resumable)");
  bounds_cmd->add_option("design", o.design, "design file (TOML): field from its friction_pp/rolling_friction axes")
      ->required();
  bounds_cmd->add_option("--out", o.dir, "folder for the runs (reused on a repeated call)")->required();
  bounds_cmd->add_option("--wide", o.wide, "wide openings, m (default: the design's openings)")->delimiter(',');
  bounds_cmd->add_option("--ced-min", o.ced_min, "bracket low end, J/m3 (everything must flow there)")
      ->check(CLI::PositiveNumber);
  bounds_cmd->add_option("--ced-max", o.ced_max, "bracket high end, J/m3 (lowest-friction corner must arch)")
      ->check(CLI::PositiveNumber);
  bounds_cmd->add_option("--rel-tol", o.rel_tol, "stop when hi/lo - 1 < this")->check(CLI::Range(1e-6, 10.0));
  for (auto* c : {run_cmd, one_cmd, slurm_cmd, bounds_cmd}) {
    c->add_option("-T,--threads", o.threads, "threads per run")->check(CLI::PositiveNumber);
    c->add_option("--solver", o.solver, "dem-run executable (default: next to dem-sweep)");
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? dd::kExitOk : dd::kExitConfigError;
  }
  const std::pair<CLI::App*, int (*)(const Options&)> verbs[] = {
      {plan_cmd, cmd_plan},        {run_cmd, cmd_run},       {one_cmd, cmd_run_one},
      {slurm_cmd, cmd_emit_slurm}, {bounds_cmd, cmd_bounds}, {collect_cmd, cmd_collect}};
  try {
    for (const auto& [verb, cmd] : verbs)
      if (*verb) return cmd(o);
    return dd::kExitOk;  // not reached: CLI11 requires one verb
  } catch (const std::exception& e) {
    return dd::report_error("dem-sweep", e);  // docs/errors.md
  }
}
