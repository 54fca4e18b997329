/// dem-import-liggghts: turns a LIGGGHTS run of an exported deck (dump custom files, mass file) into our HDF5
/// run file, so dem-angles and dem-sweep read it like a run of dem-run, and a settled LIGGGHTS dump into a packing
/// for fill.packing_file (docs/liggghts.md).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>

#include "solver/case/case_file.hpp"
#include "solver/core/errors.hpp"
#include "solver/geometry/frame.hpp"
#include "solver/io/liggghts_import.hpp"
#include "solver/io/run_file.hpp"
#include "solver/io/safe_file.hpp"

namespace {

struct Options {
  std::string dir;
  std::string case_path;  ///< default: <dir>/case.toml written by the export
  std::vector<std::string> overrides;
  std::string out;
  int ranks = 1;
  double wall_time_s = 0.0;
  std::string frame_offset;  ///< DX,DY,DZ (m), "" = 0,0,0
  std::string packing_out;
  std::string dump;          ///< the dump for --packing-out (default: the deck's settled snapshot)
  std::int64_t dump_timestep = -1;
};

/// One stderr line per snapshot with particles in neither box of the case.
void note_outside(const dd::CaseConfig& c, const dd::RunResult& r, const dd::io::LiggghtsImportInputs& in) {
  for (std::size_t k = 0; k < r.snapshots.size(); ++k) {
    const auto& s = r.snapshots[k];
    std::size_t n = 0;
    for (const auto& x : s.x) n += dd::apparatus_region(c.apparatus, x) == dd::ApparatusRegion::outside ? 1 : 0;
    if (n == 0) continue;
    std::fprintf(stderr,
                 "dem-import-liggghts: note: snapshot '%s' (%s): %zu of %zu particles (%.3g %%) outside the "
                 "apparatus (see --frame-offset)\n",
                 s.label.c_str(), in.snapshot_files[k].c_str(), n, s.x.size(),
                 100.0 * static_cast<double>(n) / static_cast<double>(s.x.size()));
  }
}

int run(const Options& o) {
  namespace fs = std::filesystem;
  if (o.out.empty() && o.packing_out.empty()) throw dd::ConfigError("give --out RUN.h5, --packing-out PACK.h5 or both");
  if (o.dir.empty() && (!o.out.empty() || o.dump.empty()))
    throw dd::ConfigError(o.out.empty() ? "--packing-out needs --dump FILE or --dir DIR (its settled dump)"
                                        : "--out needs --dir DIR (the deck LIGGGHTS ran in)");
  if (o.dir.empty() && o.case_path.empty()) throw dd::ConfigError("--dump without --dir needs --case CASE.toml");
  dd::Vec3 offset = dd::Vec3::Zero();
  if (!o.frame_offset.empty()) {
    std::string problem;
    const auto v = dd::parse_frame_offset(o.frame_offset, &problem);
    if (!v) throw dd::ConfigError("--frame-offset: " + problem);
    offset = *v;
  }
  const std::string case_path = o.case_path.empty() ? (fs::path(o.dir) / "case.toml").string() : o.case_path;
  const dd::CaseConfig c = dd::load_case(case_path, o.overrides);
  // Everything is read and checked before anything is written.
  dd::io::LiggghtsImportInputs in;
  if (!o.dir.empty()) {
    in = dd::io::read_export_info(o.dir);
    in.ranks = o.ranks;
    in.wall_time_s = o.wall_time_s;
    in.frame_offset_m = offset;
  }
  dd::RunResult r;
  if (!o.out.empty()) {
    r = dd::io::import_liggghts_run(c, in);
    note_outside(c, r, in);
  }
  dd::io::Packing pk;
  std::string dump;
  if (!o.packing_out.empty()) {
    dump = o.dump.empty() ? dd::io::settled_dump_file(in) : o.dump;
    pk = dd::io::packing_from_dump(c, dump, offset, o.dump_timestep);
  }
  // No output onto an input (--out <its own dump> would destroy the dump), and the outputs together or not at all.
  std::vector<std::string> inputs = {case_path, dump};
  if (!o.dir.empty()) inputs.push_back((fs::path(o.dir) / "liggghts_export.txt").string());
  inputs.insert(inputs.end(), in.snapshot_files.begin(), in.snapshot_files.end());
  inputs.push_back(in.mass_file);
  for (const auto& [out, what] : {std::pair{o.out, "--out"}, std::pair{o.packing_out, "--packing-out"}}) {
    if (out.empty()) continue;
    const std::string clash = dd::io::output_clashes(out, inputs);
    if (!clash.empty())
      throw dd::ConfigError(std::string(what) + " " + out + " is also an input (" + clash +
                            "); choose another output path");
  }
  if (!o.out.empty() && dd::io::same_file(o.out, o.packing_out))
    throw dd::ConfigError("--out and --packing-out name the same file " + o.out);
  dd::io::OutputSet outputs;
  if (!o.out.empty()) outputs.add(o.out, dd::io::run_file_image(c, r));
  if (!o.packing_out.empty()) outputs.add(o.packing_out, dd::io::packing_image(c, pk.particles, pk.fill_top_z_m));
  outputs.commit();
  if (!o.out.empty()) {
    std::printf("dem-import-liggghts: %s | mass loss %.4g kg of %.4g kg | %lld particles, %zu snapshots -> %s\n",
                r.arching ? "arching" : "flow", r.mass_loss_kg, r.mass_initial_kg,
                static_cast<long long>(r.particle_count), r.snapshots.size(), o.out.c_str());
  }
  if (!o.packing_out.empty()) {
    std::printf("dem-import-liggghts: packing of %zu particles, fill top %.4g m, from %s -> %s\n",
                pk.particles.size(), pk.fill_top_z_m, dump.c_str(), o.packing_out.c_str());
  }
  return dd::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dem-import-liggghts: a LIGGGHTS run of an exported deck -> drawdown-dem HDF5 run file; a settled "
               "LIGGGHTS dump -> packing for fill.packing_file"};
  Options o;
  app.add_option("--dir", o.dir, "directory of the exported deck after LIGGGHTS ran in it");
  app.add_option("--case", o.case_path, "case file (default: <dir>/case.toml, the case as exported)");
  app.add_option("--set", o.overrides, "override a case key (repeatable)");
  app.add_option("--out", o.out, "run file to write (needs --dir)");
  app.add_option("--ranks", o.ranks, "MPI ranks LIGGGHTS ran on (recorded as threads)")->check(CLI::Range(1, 100000));
  app.add_option("--wall-time", o.wall_time_s, "wall time of the LIGGGHTS run, s (recorded)");
  app.add_option("--frame-offset", o.frame_offset, "dumps in their deck's own frame: DX,DY,DZ (m), the position in "
                 "the dump's frame of our origin (slot centre, mid-depth, top of the upper floor); default 0,0,0");
  app.add_option("--packing-out", o.packing_out, "write a settled packing (HDF5, for fill.packing_file) from a dump");
  app.add_option("--dump", o.dump, "dump for --packing-out (default: the settled snapshot of --dir)");
  app.add_option("--dump-timestep", o.dump_timestep, "frame of --dump by timestep (default: the last frame)")
      ->check(CLI::NonNegativeNumber);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? dd::kExitOk : dd::kExitConfigError;
  }
  try {
    return run(o);
  } catch (const std::exception& e) {
    return dd::report_error("dem-import-liggghts", e);  // docs/errors.md
  }
}
