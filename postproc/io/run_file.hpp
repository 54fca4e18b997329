#pragma once
/// Reading (and, for tests and synthetic data, writing) the HDF5 run file of docs/coordinates-and-run-file.md.
#include <optional>
#include <string>
#include <vector>

#include "postproc/particles/particles.hpp"
#include "solver/geometry/apparatus_geometry.hpp"

namespace dd::postproc {

/// What postproc takes from a run file.
struct RunSnapshot {
  ApparatusGeometry geometry;       ///< from /geometry attrs
  Particles particles;              ///< the chosen snapshot
  std::string snapshot_name;        ///< e.g. s004
  std::string snapshot_label;       ///< e.g. end
  double time_s = 0.0;
  std::optional<double> mass_loss_kg;  ///< /summary attr, if present
  std::string flow_state;              ///< /summary attr flow_state (flow or arching), "" if absent
};

/// Reads geometry and one snapshot: `snapshot` empty = the one named by /snapshots attr `final`; otherwise a
/// snapshot group name (s003) or label (settled). Throws IoError if the file cannot be opened, InputError if the
/// layout is wrong (names the missing object), a position, radius or geometry value is not finite, or the file is
/// so damaged that libhdf5 crashes on it (read in a child process first).
RunSnapshot read_run_file(const std::string& path, const std::string& snapshot = "");

/// Names and labels of the snapshots in a run file, in name order.
std::vector<std::pair<std::string, std::string>> list_snapshots(const std::string& path);

/// Minimal writer of the same layout (geometry, snapshots, summary); written to PATH.part then renamed.
/// Used by tests and the synthetic-data subcommand; the solver has its own writer.
struct RunFileSnapshotOut {
  std::string label;
  double time_s = 0.0;
  Particles particles;
};
void write_run_file(const std::string& path, const ApparatusGeometry& geometry,
                    const std::vector<RunFileSnapshotOut>& snapshots, double mass_loss_kg,
                    const std::string& flow_state);
/// The bytes of that file (for outputs published together, dd::io::OutputSet).
std::string run_file_bytes(const ApparatusGeometry& geometry, const std::vector<RunFileSnapshotOut>& snapshots,
                           double mass_loss_kg, const std::string& flow_state);

/// True if the file starts with the HDF5 signature.
bool looks_like_hdf5(const std::string& path);

}  // namespace dd::postproc
