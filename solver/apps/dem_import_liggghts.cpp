/// dem-import-liggghts: turns a LIGGGHTS run of an exported deck (dump custom files, mass file) into our HDF5
/// run file, so dem-angles and dem-sweep read it like a run of dem-run (docs/liggghts.md).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "case/case_file.hpp"
#include "core/errors.hpp"
#include "io/liggghts_import.hpp"
#include "io/run_file.hpp"

namespace {

struct Options {
  std::string dir;
  std::string case_path;  ///< default: <dir>/case.toml written by the export
  std::vector<std::string> overrides;
  std::string out;
  int ranks = 1;
  double wall_time_s = 0.0;
};

int run(const Options& o) {
  namespace fs = std::filesystem;
  const std::string case_path = o.case_path.empty() ? (fs::path(o.dir) / "case.toml").string() : o.case_path;
  const dd::CaseConfig c = dd::load_case(case_path, o.overrides);
  dd::io::LiggghtsImportInputs in = dd::io::read_export_info(o.dir);
  in.ranks = o.ranks;
  in.wall_time_s = o.wall_time_s;
  const dd::RunResult r = dd::io::import_liggghts_run(c, in);  // everything is read before anything is written
  dd::io::write_run_file(o.out, c, r);
  std::printf("dem-import-liggghts: %s | mass loss %.4g kg of %.4g kg | %lld particles, %zu snapshots -> %s\n",
              r.arching ? "arching" : "flow", r.mass_loss_kg, r.mass_initial_kg,
              static_cast<long long>(r.particle_count), r.snapshots.size(), o.out.c_str());
  return dd::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dem-import-liggghts: a LIGGGHTS run of an exported deck -> drawdown-dem HDF5 run file"};
  Options o;
  app.add_option("--dir", o.dir, "directory of the exported deck after LIGGGHTS ran in it")->required();
  app.add_option("--case", o.case_path, "case file (default: <dir>/case.toml, the case as exported)");
  app.add_option("--set", o.overrides, "override a case key (repeatable)");
  app.add_option("--out", o.out, "run file to write")->required();
  app.add_option("--ranks", o.ranks, "MPI ranks LIGGGHTS ran on (recorded as threads)")->check(CLI::Range(1, 100000));
  app.add_option("--wall-time", o.wall_time_s, "wall time of the LIGGGHTS run, s (recorded)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : dd::kExitConfigError;
  }
  try {
    return run(o);
  } catch (const dd::ConfigError& e) {
    std::cerr << "dem-import-liggghts: bad input: " << e.what() << "\n";
    return dd::kExitConfigError;
  } catch (const dd::IoError& e) {
    std::cerr << "dem-import-liggghts: I/O error: " << e.what() << "\n";
    return dd::kExitIoError;
  } catch (const std::exception& e) {
    std::cerr << "dem-import-liggghts: internal error: " << e.what() << "\n";
    return dd::kExitFailure;
  }
}
