#pragma once
/// Import of a LIGGGHTS run (dump custom files and the mass-over-time text file of the exported deck) into our
/// RunResult, so that it can be written as an ordinary run file (docs/liggghts.md).
#include <cstdint>
#include <string>
#include <vector>

#include "case/case_config.hpp"
#include "run/drawdown_run.hpp"

namespace dd::io {

/// One frame of a LIGGGHTS `dump custom` file.
struct DumpFrame {
  std::int64_t timestep = 0;
  std::vector<std::int64_t> id;  ///< LIGGGHTS ids (ours + 1)
  std::vector<Vec3> x, v, w;
  std::vector<double> radius;
};

/// Reads every frame of a dump custom file; the columns may come in any order, but id x y z vx vy vz omegax
/// omegay omegaz radius must all be present. Throws ConfigError naming the file and line when it is truncated
/// or malformed, IoError when it cannot be opened.
std::vector<DumpFrame> read_dump_custom(const std::string& path);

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
};

/// Reads liggghts_export.txt written by export_liggghts (paths made relative to `dir`).
LiggghtsImportInputs read_export_info(const std::string& dir);

/// Builds the run result: snapshots from the dumps (ids made ours again, sorted by id), load-cell masses from
/// the mass file, mass loss and flow state from the first ("settled") and last snapshots as dem-run computes them.
RunResult import_liggghts_run(const CaseConfig& c, const LiggghtsImportInputs& in);

}  // namespace dd::io
