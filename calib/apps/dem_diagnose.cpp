// dem-diagnose: the discrepancy loop (docs/diagnose.md). `run` names what the base model gets wrong and which
// candidate extension explains it; `synth` writes synthetic measurements with a hidden effect for tests.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>

#include "calib/diagnose/diagnose.hpp"
#include "calib/errors.hpp"

namespace {

using namespace dd::calib;

struct Options {
  std::string config, meas, out, solver, out_of_family;
  std::vector<std::string> sweeps;
  int procs = 1, threads = 1;
  std::uint64_t seed = 1;
  bool null_model = false, quiet = false;
  std::vector<double> openings;
};

RunOptions run_options(const Options& o) {
  RunOptions ro;
  ro.solver = o.solver.empty() ? default_solver_path() : o.solver;
  if (!std::filesystem::exists(ro.solver)) throw InputError(ro.solver, "solver not found (use --solver)");
  ro.procs = o.procs;
  ro.threads = o.threads;
  ro.progress = !o.quiet;
  return ro;
}

int cmd_run(const Options& o) {
  const DiagnoseInputs in{o.config, o.meas, o.sweeps, o.out, run_options(o)};
  const Diagnosis d = diagnose(in);
  std::printf("finding: %s; named cause: %s\n%s\nreport: %s/report.md (%d solver runs started)\n",
              to_string(d.finding), d.named_cause.c_str(), d.verdict.c_str(), o.out.c_str(), d.solver_runs);
  return dd::kExitOk;
}

int cmd_synth(const Options& o) {
  const RunOptions ro = run_options(o);
  const DiagnoseConfig c = read_diagnose_config(o.config);
  const OutOfFamily* oof = o.out_of_family.empty() ? nullptr : &find_out_of_family(c, o.out_of_family);
  const SynthResult r = synthesize(c, o.openings, o.seed, o.null_model, oof, o.out, ro);
  std::printf("synthetic measurements: %s (hidden: %s, strength %g; truth in %s)\n", r.measured_file.c_str(),
              r.candidate.c_str(), r.strength, r.truth_file.c_str());
  return dd::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dem-diagnose: what the simulation gets wrong, the named cause, and the gain of extending the model"};
  app.require_subcommand(1);
  Options o;
  auto* run_cmd = app.add_subcommand("run", "diagnose measurements against a base sweep (resumable)");
  run_cmd->add_option("config", o.config, "diagnosis file (TOML)")->required();
  run_cmd->add_option("--measurements", o.meas, "measurement file (TOML, docs/calibration.md)")->required();
  run_cmd->add_option("--base-sweep", o.sweeps,
                      "dem-sweep folder of the base model (manifest.csv, results.csv); repeat it to merge several "
                      "folders into one design ([surrogate] kind = \"gp\")")
      ->required()
      ->allow_extra_args(false);  // one folder per --base-sweep
  run_cmd->add_option("--out", o.out, "output folder (report.md, report.json, figures, runs)")->required();
  auto* synth_cmd = app.add_subcommand("synth", "synthetic measurements with a hidden effect drawn from --seed");
  synth_cmd->add_option("config", o.config, "diagnosis file (TOML) with a [synth] table")->required();
  synth_cmd->add_option("--seed", o.seed, "draws the hidden candidate, its strength and the noise")->required();
  synth_cmd->add_option("--openings", o.openings, "slot widths, m")->delimiter(',')->required();
  synth_cmd->add_option("--out", o.out, "output folder (measured.toml, truth.toml, runs)")->required();
  auto* null_flag = synth_cmd->add_flag("--null", o.null_model, "no hidden effect: data of the base model itself");
  synth_cmd->add_option("--out-of-family", o.out_of_family,
                        "hide the [[out_of_family]] entry NAME instead of a candidate (an effect no candidate models)")
      ->excludes(null_flag);
  for (auto* c : {run_cmd, synth_cmd}) {
    c->add_option("-P,--procs", o.procs, "concurrent solver runs")->check(CLI::PositiveNumber);
    c->add_option("-T,--threads", o.threads, "threads per run")->check(CLI::PositiveNumber);
    c->add_option("--solver", o.solver, "dem-run executable (default: next to dem-diagnose)");
    c->add_flag("--quiet", o.quiet, "no progress lines");
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? dd::kExitOk : dd::kExitConfigError;
  }
  try {
    return *run_cmd ? cmd_run(o) : cmd_synth(o);
  } catch (const std::exception& e) {
    return dd::report_error("dem-diagnose", e);  // docs/errors.md
  }
}
