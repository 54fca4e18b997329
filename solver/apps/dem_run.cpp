/// dem-run: runs one draw-down case and writes its run file (docs/dem-run.md).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <thread>

#include "solver/case/case_file.hpp"
#include "solver/core/errors.hpp"
#include "solver/io/liggghts_export.hpp"
#include "solver/io/safe_file.hpp"
#include "solver/run/drawdown_run.hpp"
#include "solver/run/setup.hpp"
#include "solver/sim/insertion.hpp"

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

struct Options {
  std::string case_path;
  std::vector<std::string> overrides;
  int threads = 0;
  std::string out;
  bool quiet = false;
  bool resume = false;
  bool check_only = false;
  std::string save_packing;
  std::int64_t halt_after_steps = -1;
  std::string export_liggghts;
  double liggghts_open_time = -1.0;
  std::string liggghts_insertion = "lattice";
  bool allow_large = false;
};

/// Refuses an output path that names an input (dem-run c.toml --out c.toml would destroy the case).
void refuse_clash(const std::string& out, const std::vector<std::string>& inputs, const std::string& what) {
  if (out.empty()) return;
  const std::string in = dd::io::output_clashes(out, inputs);
  if (!in.empty())
    throw dd::ConfigError(what + " " + out + " is also an input (" + in + "); choose another output path");
}

int run(const Options& o) {
  const dd::CaseConfig c = dd::load_case(o.case_path, o.overrides);
  dd::RunOptions ro;
  ro.threads = o.threads > 0 ? o.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  ro.out_path = o.out.empty() ? std::filesystem::path(o.case_path).stem().string() + ".h5" : o.out;
  ro.progress = !o.quiet && isatty(STDERR_FILENO);
  ro.resume = o.resume;
  ro.halt_after_steps = o.halt_after_steps;
  ro.save_packing_path = o.save_packing;
  ro.stop_requested = &g_stop;
  // Before any work: the estimated particles, memory and steps against the limits, and no output onto an input.
  dd::check_resources(c, dd::ResourceLimits{}, !o.allow_large);
  const std::vector<std::string> inputs = {o.case_path, c.fill.packing_file};
  if (!o.export_liggghts.empty()) {
    for (const char* name : {"in.drawdown", "upper_box.stl", "flaps.stl", "lower_box.stl", "particles.data",
                             "case.toml", "liggghts_export.txt"})
      refuse_clash((std::filesystem::path(o.export_liggghts) / name).string(), inputs, "--export-liggghts writes");
  } else if (!o.check_only) {
    refuse_clash(ro.out_path, inputs, "--out");
    refuse_clash(ro.out_path + ".ckpt", inputs, "the checkpoint");
    refuse_clash(ro.save_packing_path, inputs, "--save-packing");
    if (!ro.save_packing_path.empty() && dd::io::same_file(ro.save_packing_path, ro.out_path))
      throw dd::ConfigError("--save-packing and --out name the same file " + ro.out_path);
  }
  if (!o.export_liggghts.empty()) {
    dd::io::LiggghtsExportOptions eo;
    eo.open_time_s = o.liggghts_open_time;
    eo.insertion = o.liggghts_insertion == "pack" ? dd::io::LiggghtsInsertion::kPack : dd::io::LiggghtsInsertion::kLattice;
    const auto r = dd::io::export_liggghts(c, o.export_liggghts, eo);
    std::printf("dem-run: LIGGGHTS deck for %lld particles, dt %.4g s, %lld steps -> %s/in.drawdown\n",
                static_cast<long long>(r.particle_count), r.dt_s, static_cast<long long>(r.total_steps),
                o.export_liggghts.c_str());
    return dd::kExitOk;
  }
  if (o.check_only) {
    dd::check_cohesion_stability(c);
    const auto ts = dd::choose_time_step(c);
    std::printf("%s: valid; %lld particles, dt = %.4g s (%.3g of the Rayleigh time %.4g s)\n", o.case_path.c_str(),
                static_cast<long long>(dd::particle_count_for_fill(c)), ts.dt_s, ts.rayleigh_fraction, ts.rayleigh_time_s);
    return dd::kExitOk;
  }
  try {
    const dd::RunResult r = dd::run_drawdown(c, ro);
    const double pct = r.mass_initial_kg > 0 ? 100.0 * r.mass_loss_kg / r.mass_initial_kg : 0.0;
    const double flowed_s = r.end_time_s - r.flap_open_time_s;
    std::printf("dem-run: %s | mass loss %.4g kg of %.4g kg (%.1f %%) | lower box %.4g kg | ended after %.3g s of flow "
                "(%s) | %lld particles, %lld steps, dt %.3g s | wall %.1f s (loop %.2f s) on %d threads%s -> %s\n",
                r.arching ? "arching" : "flow", r.mass_loss_kg, r.mass_initial_kg, pct, r.mass_lower_kg, flowed_s,
                r.stop_reason == "discharge_ended" ? "discharge ended" : "time.flow_time_s reached",
                static_cast<long long>(r.particle_count), static_cast<long long>(r.steps), r.dt_s, r.wall_time_s,
                r.loop_time_s, r.threads, r.settled ? "" : " (bed not settled when the flaps opened)", ro.out_path.c_str());
    if (r.stop_reason != "discharge_ended" && r.discharge_ended_time_s >= 0)
      std::printf("dem-run: the discharge ended after %.3g s of flow (snapshot \"discharge_ended\"; wall %.1f s then)\n",
                  r.discharge_ended_time_s - r.flap_open_time_s, r.discharge_ended_wall_s);
    return dd::kExitOk;
  } catch (const dd::PhysicsError& e) {
    dd::write_unstable_run_file(c, ro.out_path, e.what(), ro.threads);
    throw;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dem-run: simulate one draw-down test (SI units) and write an HDF5 run file"};
  Options o;
  bool print_schema = false;
  app.add_option("case", o.case_path, "case file (TOML), e.g. data/cases/small.toml");
  app.add_option("--set", o.overrides, "override a case key, e.g. --set contact.ced_j_m3=3e5 (repeatable)");
  app.add_option("--threads", o.threads, "OpenMP threads (default: all cores); results are reproducible per count")
      ->check(CLI::Range(1, 1024));
  app.add_option("--out", o.out, "run file to write (default: <case name>.h5 here)");
  app.add_flag("--quiet,-q", o.quiet, "no progress line");
  app.add_flag("--resume", o.resume, "continue from <out>.ckpt if it exists");
  app.add_flag("--check", o.check_only, "validate the case and print particle count and time step, run nothing");
  app.add_option("--save-packing", o.save_packing, "write the settled packing (HDF5) for fill.packing_file");
  app.add_option("--export-liggghts", o.export_liggghts,
                 "write an equivalent LIGGGHTS 3.8 deck into this directory and exit (docs/liggghts.md)");
  app.add_option("--liggghts-open-time", o.liggghts_open_time,
                 "with --export-liggghts: flap opening time, s (default fill.settle_max_time_s)");
  app.add_option("--liggghts-insertion", o.liggghts_insertion,
                 "with --export-liggghts: lattice (our initial particles, default) or pack (fix insert/pack)")
      ->check(CLI::IsMember({"lattice", "pack"}));
  app.add_flag("--print-schema", print_schema, "print every case key as a Markdown table and exit");
  app.add_flag("--allow-large", o.allow_large,
               "run cases over the limits checked before a run (2e6 particles, 2e9 steps, 80 % of this machine's "
               "memory), e.g. on a cluster node");
  app.add_option("--halt-after-steps", o.halt_after_steps, "testing: exit abruptly at this step, as a kill would")
      ->group("");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? dd::kExitOk : dd::kExitConfigError;
  }
  if (print_schema) {
    std::cout << dd::case_schema_markdown();
    return dd::kExitOk;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    if (o.case_path.empty()) throw dd::ConfigError("a case file is required (see --help)");
    return run(o);
  } catch (const std::exception& e) {
    return dd::report_error("dem-run", e);  // docs/errors.md
  }
}
