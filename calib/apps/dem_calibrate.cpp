// dem-calibrate: calibration in waves of emulators and history matching over dem-sweep folders
// (docs/calibrate.md). A thin CLI: options into a CalibrateRequest, one library call per verb, exceptions to
// exit codes (docs/errors.md).
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>

#include "calib/calibrate/calibration.hpp"
#include "calib/errors.hpp"

namespace {

using namespace dd::calib;

struct Options {
  CalibrateRequest request;  ///< what the options fill directly (folder, files, -P, SLURM settings)
  std::string solver, check_solver;
  int threads = 1;
  bool quiet = false, no_plots = false, no_check = false;
};

std::string beside_self(const std::string& name) {
  std::error_code ec;
  const auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? name : (p.parent_path() / name).string();
}

/// The request of `verb` with the settings every verb shares (solver, threads, progress, SLURM executables).
CalibrateRequest request_for(const Options& o, const char* verb) {
  CalibrateRequest r = o.request;
  r.verb = verb;
  r.run.solver = o.solver.empty() ? default_solver_path() : o.solver;
  r.run.threads = o.threads;
  r.run.progress = !o.quiet;
  r.plots = !o.no_plots;
  r.slurm_options.threads = o.threads;
  r.slurm_options.sweep_exe = beside_self("dem-sweep");
  r.slurm_options.solver = std::filesystem::absolute(r.run.solver).string();
  return r;
}

/// The verbs that start solver runs need the solver to exist.
CalibrateRequest running_request(const Options& o, const char* verb) {
  CalibrateRequest r = request_for(o, verb);
  if (!std::filesystem::exists(r.run.solver)) throw InputError(r.run.solver, "solver not found (use --solver)");
  return r;
}

int cmd_plan(const Options& o) {
  CalibrateRequest r = request_for(o, "plan");
  if (!o.no_check) {
    r.check_solver = o.check_solver.empty() ? default_solver_path() : o.check_solver;
    if (o.check_solver.empty() && !std::filesystem::exists(r.check_solver)) r.check_solver.clear();  // none beside
  }
  calibrate_main(r, std::cout);
  return dd::kExitOk;
}

int cmd_run(const Options& o) {
  calibrate_main(running_request(o, "run"), std::cout);
  return dd::kExitOk;
}

int cmd_target(const Options& o) {
  calibrate_main(running_request(o, "target"), std::cout);
  return dd::kExitOk;
}

int cmd_status(const Options& o) {
  calibrate_main(request_for(o, "status"), std::cout);
  return dd::kExitOk;
}

int cmd_report(const Options& o) {
  calibrate_main(request_for(o, "report"), std::cout);
  return dd::kExitOk;
}

/// The options of run and target: the local pool or a SLURM array.
void add_run_options(CLI::App* c, Options& o) {
  CalibrateRequest& r = o.request;
  c->add_option("-P,--procs", r.run.procs, "concurrent runs (local pool)")->check(CLI::PositiveNumber);
  c->add_option("-T,--threads", o.threads, "threads per run")->check(CLI::PositiveNumber);
  c->add_option("--max-runs", r.run.max_runs, "start at most N runs in this call, then stop");
  c->add_option("--solver", o.solver, "dem-run executable (default: next to dem-calibrate)");
  c->add_flag("--quiet", o.quiet, "no progress lines");
  c->add_flag("--slurm", r.slurm, "each wave as a SLURM array (DIR/wave<k>/sweep.sbatch) instead of the local pool");
  c->add_flag("--submit", r.submit, "with --slurm: submit with `sbatch --wait` and go on when the array is done");
  c->add_option("--max-parallel", r.slurm_options.max_parallel, "SLURM array throttle (%N)");
  c->add_option("--partition", r.slurm_options.partition, "SLURM partition");
  c->add_option("--time", r.slurm_options.time_limit, "SLURM time limit per task");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dem-calibrate: emulators, history matching in waves and a credible region"};
  app.require_subcommand(1);
  Options o;
  CalibrateRequest& r = o.request;
  auto* plan = app.add_subcommand("plan", "validate a calibration file and plan wave 1 into DIR");
  plan->add_option("config", r.config, "calibration file (TOML)")->required();
  plan->add_option("--out", r.dir, "calibration folder")->required();
  plan->add_option("--measurements", r.measurements, "measurement file instead of the file's `measurements`");
  plan->add_option("--solver", o.check_solver,
                   "dem-run that checks the runs' case keys (default: next to dem-calibrate)");
  plan->add_flag("--no-check", o.no_check, "do not check the case keys with the solver");
  auto* run = app.add_subcommand("run", "run the waves until a stop rule, then the confirmation runs (resumable)");
  run->add_option("dir", r.dir, "calibration folder")->required();
  auto* target = app.add_subcommand("target", "run the file's [truth] and write a synthetic measurement file");
  target->add_option("config", r.config, "calibration file (TOML) with a [truth] table")->required();
  target->add_option("--out", r.dir, "folder of the truth's runs; its measurements.toml is the result")->required();
  target->add_option("--measurements", r.measurements, "template measurement file instead of the file's");
  for (auto* c : {run, target}) add_run_options(c, o);
  auto* status = app.add_subcommand("status", "what has run, each wave's NROY volume, what comes next");
  status->add_option("dir", r.dir, "calibration folder")->required();
  auto* report = app.add_subcommand("report", "report.md, report.json and figures of the waves analysed so far");
  report->add_option("dir", r.dir, "calibration folder")->required();
  report->add_option("--out", r.report_dir, "output folder (default DIR/report)");
  report->add_flag("--no-plots", o.no_plots, "report only");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? dd::kExitOk : dd::kExitConfigError;
  }
  const std::pair<CLI::App*, int (*)(const Options&)> verbs[] = {
      {plan, cmd_plan}, {run, cmd_run}, {target, cmd_target}, {status, cmd_status}, {report, cmd_report}};
  try {
    for (const auto& [verb, cmd] : verbs)
      if (*verb) return cmd(o);
    return dd::kExitOk;  // not reached: CLI11 requires one verb
  } catch (const std::exception& e) {
    return dd::report_error("dem-calibrate", e);  // docs/errors.md
  }
}
