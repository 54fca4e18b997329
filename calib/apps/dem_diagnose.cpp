// dem-diagnose: the discrepancy loop (docs/diagnose.md). `run` names what the base model gets wrong and which
// candidate extension explains it; `synth` writes synthetic measurements with a hidden effect for tests.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "calib/diagnose/diagnose.hpp"
#include "calib/errors.hpp"

int main(int argc, char** argv) {
  using namespace dd::calib;
  CLI::App app{"dem-diagnose: what the simulation gets wrong, the named cause, and the gain of extending the model"};
  app.require_subcommand(1);
  std::string config, meas, sweep, out, solver;
  int procs = 1, threads = 1;
  std::uint64_t seed = 1;
  bool null_model = false, quiet = false;
  std::vector<double> openings;
  auto* run_cmd = app.add_subcommand("run", "diagnose measurements against a base sweep (resumable)");
  run_cmd->add_option("config", config, "diagnosis file (TOML)")->required();
  run_cmd->add_option("--measurements", meas, "measurement file (TOML, docs/calibration.md)")->required();
  run_cmd->add_option("--base-sweep", sweep, "dem-sweep folder of the base model (manifest.csv, results.csv)")
      ->required();
  run_cmd->add_option("--out", out, "output folder (report.md, report.json, figures, runs)")->required();
  auto* synth_cmd = app.add_subcommand("synth", "synthetic measurements with a hidden effect drawn from --seed");
  synth_cmd->add_option("config", config, "diagnosis file (TOML) with a [synth] table")->required();
  synth_cmd->add_option("--seed", seed, "draws the hidden candidate, its strength and the noise")->required();
  synth_cmd->add_option("--openings", openings, "slot widths, m")->delimiter(',')->required();
  synth_cmd->add_option("--out", out, "output folder (measured.toml, truth.toml, runs)")->required();
  synth_cmd->add_flag("--null", null_model, "no hidden effect: data of the base model itself");
  for (auto* c : {run_cmd, synth_cmd}) {
    c->add_option("-P,--procs", procs, "concurrent solver runs")->check(CLI::PositiveNumber);
    c->add_option("-T,--threads", threads, "threads per run")->check(CLI::PositiveNumber);
    c->add_option("--solver", solver, "dem-run executable (default: next to dem-diagnose)");
    c->add_flag("--quiet", quiet, "no progress lines");
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    RunOptions ro;
    ro.solver = solver.empty() ? default_solver_path() : solver;
    if (!std::filesystem::exists(ro.solver)) throw InputError(ro.solver, "solver not found (use --solver)");
    ro.procs = procs;
    ro.threads = threads;
    ro.progress = !quiet;
    if (*run_cmd) {
      DiagnoseInputs in{config, meas, sweep, out, ro};
      const Diagnosis d = diagnose(in);
      std::printf("named cause: %s\n%s\nreport: %s/report.md (%d solver runs started)\n", d.named_cause.c_str(),
                  d.verdict.c_str(), out.c_str(), d.solver_runs);
    } else {
      const DiagnoseConfig c = read_diagnose_config(config);
      const SynthResult r = synthesize(c, openings, seed, null_model, out, ro);
      std::printf("synthetic measurements: %s (hidden: %s, strength %g; truth in %s)\n", r.measured_file.c_str(),
                  r.candidate.c_str(), r.strength, r.truth_file.c_str());
    }
    return 0;
  } catch (const InputError& e) {
    std::cerr << "dem-diagnose: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "dem-diagnose: " << e.what() << "\n";
    return 1;
  }
}
