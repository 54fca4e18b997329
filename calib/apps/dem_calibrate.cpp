// dem-calibrate: calibration in waves of emulators and history matching over dem-sweep folders
// (docs/calibrate.md). A thin CLI: options into a CalibrateRequest, one library call, exceptions to exit codes
// (2 bad input, 1 a failed run or I/O).
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>

#include "calib/calibrate/calibration.hpp"
#include "calib/errors.hpp"

namespace {

std::string beside_self(const std::string& name) {
  std::error_code ec;
  const auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? name : (p.parent_path() / name).string();
}

}  // namespace

int main(int argc, char** argv) {
  using namespace dd::calib;
  CLI::App app{"dem-calibrate: emulators, history matching in waves and a credible region"};
  app.require_subcommand(1);
  CalibrateRequest r;
  std::string solver;
  int threads = 1;
  bool quiet = false, no_plots = false;
  auto* plan = app.add_subcommand("plan", "validate a calibration file and plan wave 1 into DIR");
  plan->add_option("config", r.config, "calibration file (TOML)")->required();
  plan->add_option("--out", r.dir, "calibration folder")->required();
  plan->add_option("--measurements", r.measurements, "measurement file instead of the file's `measurements`");
  std::string check_solver;
  bool no_check = false;
  plan->add_option("--solver", check_solver,
                   "dem-run that checks the runs' case keys (default: next to dem-calibrate)");
  plan->add_flag("--no-check", no_check, "do not check the case keys with the solver");
  auto* run = app.add_subcommand("run", "run the waves until a stop rule, then the confirmation runs (resumable)");
  run->add_option("dir", r.dir, "calibration folder")->required();
  auto* target = app.add_subcommand("target", "run the file's [truth] and write a synthetic measurement file");
  target->add_option("config", r.config, "calibration file (TOML) with a [truth] table")->required();
  target->add_option("--out", r.dir, "folder of the truth's runs; its measurements.toml is the result")->required();
  target->add_option("--measurements", r.measurements, "template measurement file instead of the file's");
  for (auto* c : {run, target}) {
    c->add_option("-P,--procs", r.run.procs, "concurrent runs (local pool)")->check(CLI::PositiveNumber);
    c->add_option("-T,--threads", threads, "threads per run")->check(CLI::PositiveNumber);
    c->add_option("--max-runs", r.run.max_runs, "start at most N runs in this call, then stop");
    c->add_option("--solver", solver, "dem-run executable (default: next to dem-calibrate)");
    c->add_flag("--quiet", quiet, "no progress lines");
    c->add_flag("--slurm", r.slurm, "each wave as a SLURM array (DIR/wave<k>/sweep.sbatch) instead of the local pool");
    c->add_flag("--submit", r.submit, "with --slurm: submit with `sbatch --wait` and go on when the array is done");
    c->add_option("--max-parallel", r.slurm_options.max_parallel, "SLURM array throttle (%N)");
    c->add_option("--partition", r.slurm_options.partition, "SLURM partition");
    c->add_option("--time", r.slurm_options.time_limit, "SLURM time limit per task");
  }
  auto* status = app.add_subcommand("status", "what has run, each wave's NROY volume, what comes next");
  status->add_option("dir", r.dir, "calibration folder")->required();
  auto* report = app.add_subcommand("report", "report.md, report.json and figures of the waves analysed so far");
  report->add_option("dir", r.dir, "calibration folder")->required();
  report->add_option("--out", r.report_dir, "output folder (default DIR/report)");
  report->add_flag("--no-plots", no_plots, "report only");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  r.verb = *plan ? "plan" : *run ? "run" : *status ? "status" : *target ? "target" : "report";
  r.run.solver = solver.empty() ? default_solver_path() : solver;
  r.run.threads = threads;
  r.run.progress = !quiet;
  r.plots = !no_plots;
  if (r.verb == "plan" && !no_check) {
    r.check_solver = check_solver.empty() ? default_solver_path() : check_solver;
    if (check_solver.empty() && !std::filesystem::exists(r.check_solver)) r.check_solver.clear();  // none beside
  }
  r.slurm_options.threads = threads;
  r.slurm_options.sweep_exe = beside_self("dem-sweep");
  r.slurm_options.solver = std::filesystem::absolute(r.run.solver).string();
  try {
    if ((r.verb == "run" || r.verb == "target") && !std::filesystem::exists(r.run.solver))
      throw InputError(r.run.solver, "solver not found (use --solver)");
    calibrate_main(r, std::cout);
    return 0;
  } catch (const InputError& e) {
    std::cerr << "dem-calibrate: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "dem-calibrate: " << e.what() << "\n";
    return 1;
  }
}
