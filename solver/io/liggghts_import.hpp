#pragma once
/// Import of a LIGGGHTS run (dump custom files and the mass-over-time text file of the exported deck) into our
/// RunResult, so that it can be written as an ordinary run file (docs/liggghts.md).
#include <cstdint>
#include <string>
#include <vector>

#include "solver/case/case_config.hpp"
#include "solver/io/run_file.hpp"
#include "solver/run/drawdown_run.hpp"

namespace dd::io {

/// One frame of a LIGGGHTS `dump custom` file.
struct DumpFrame {
  std::int64_t timestep = 0;
  std::vector<std::int64_t> id;  ///< LIGGGHTS ids (ours + 1)
  std::vector<Vec3> x, v, w;
  std::vector<double> radius;
  std::vector<std::int64_t> line;  ///< line of each atom in the file (error messages)
};

/// Which columns a dump must have: kMotion: id x y z vx vy vz omegax omegay omegaz radius (the run import);
/// kPositions: id x y z radius, velocities read if present, else zero (a packing).
enum class DumpColumns { kMotion, kPositions };

/// Reads every frame of a dump custom file; the columns may come in any order (xu yu zu for x y z and diameter
/// for radius are accepted). Throws ConfigError naming the file and line when it is truncated or malformed or
/// lacks a needed column, IoError when it cannot be opened.
std::vector<DumpFrame> read_dump_custom(const std::string& path, DumpColumns need = DumpColumns::kMotion);

/// Rows of the mass file written by the deck's fix print: time_s mass_upper_kg [mass_lower_kg ...].
struct MassSeries {
  std::vector<double> time_s, mass_upper_kg, mass_lower_kg, ke_translational_j, ke_rotational_j;
};
/// Lines starting with '#' are skipped; malformed lines throw ConfigError naming file and line.
MassSeries read_mass_file(const std::string& path);

struct LiggghtsImportInputs {
  double dt_s = 0.0;
  std::int64_t open_step = 0;
  std::string mass_file;                       ///< may be empty
  std::vector<std::string> snapshot_labels;   ///< e.g. settled, t_after_opening=0.2, end
  std::vector<std::string> snapshot_files;    ///< dump custom files, same order
  int ranks = 1;
  double wall_time_s = 0.0;
  /// Position of our origin in the dumps' frame, m: ours = dump - offset (--frame-offset; 0 for exported decks).
  Vec3 frame_offset_m = Vec3::Zero();
};

/// Reads liggghts_export.txt written by export_liggghts (paths made relative to `dir`).
LiggghtsImportInputs read_export_info(const std::string& dir);

/// Builds the run result: snapshots from the dumps (ids made ours again, sorted by id), load-cell masses from
/// the mass file, mass loss and flow state from the first ("settled") and last snapshots as dem-run computes them.
RunResult import_liggghts_run(const CaseConfig& c, const LiggghtsImportInputs& in);

/// The dump file of the snapshot labelled `settled` in the export info (the first snapshot if none is).
std::string settled_dump_file(const LiggghtsImportInputs& in);

/// A settled packing for `fill.packing_file` (io::write_packing, io::read_packing) from one frame of a dump:
/// the last (timestep < 0) or the one with that timestep. Positions are moved into our frame (x - frame_offset_m),
/// ids are LIGGGHTS id - 1 in id order, velocities are dropped (a packing starts at rest), fill top = highest
/// particle top. Checked against the case, each failure a ConfigError naming the file, line and particle: unique
/// ids; radii within the case's distribution to the dump's 6 significant digits (relative 5e-6; such a radius is
/// set to the bound); every centre inside the upper box (|x| <= w/2, |y| <= d/2, z >= 0), and no sphere reaching
/// through a side wall or the floor by more than guards.max_overlap_fraction of its radius.
Packing packing_from_dump(const CaseConfig& c, const std::string& dump_path, const Vec3& frame_offset_m,
                          std::int64_t timestep = -1);

}  // namespace dd::io
