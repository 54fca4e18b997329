#pragma once
/// The draw-down job: fill the upper box, settle, open the flaps, let it flow, record the load cells and
/// snapshots, checkpoint and resume, write the run file.
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "solver/case/case_config.hpp"
#include "solver/core/vec.hpp"

namespace dd {

struct Snapshot {
  std::string label;
  double time_s = 0.0;
  std::vector<std::int64_t> id;
  std::vector<Vec3> x, v, w;
  std::vector<double> radius;
};

struct LoadCellSeries {
  std::vector<double> time_s, mass_upper_kg, mass_lower_kg, force_upper_n;
};

struct RunOptions {
  int threads = 1;
  std::string out_path;           ///< run file (HDF5); empty: nothing written
  bool progress = false;          ///< progress line on stderr
  bool resume = false;            ///< continue from <out_path>.ckpt if present
  std::int64_t halt_after_steps = -1;  ///< testing: exit the process abruptly at this step (a simulated kill)
  std::string save_packing_path;  ///< write the settled packing here
  const std::atomic<bool>* stop_requested = nullptr;  ///< set by a signal handler: checkpoint and stop
};

struct RunResult {
  std::string status = "ok";  ///< ok | unstable
  std::string message;
  double mass_initial_kg = 0.0;
  double mass_loss_kg = 0.0;
  double mass_lower_kg = 0.0;
  bool arching = false;
  bool settled = false;           ///< the kinetic-energy criterion was met before the flaps opened
  double flap_open_time_s = 0.0;
  double settled_bed_height_m = 0.0;  ///< mean of the highest particle tops over the width
  double compaction_time_s = -1.0;    ///< fill.compaction = "cohesionless": its simulated time, s; -1 without
  std::int64_t compaction_steps = 0;
  bool compaction_calm = false;       ///< its kinetic-energy criterion held (else it ran to settle_max_time_s)
  double end_time_s = 0.0;
  std::int64_t steps = 0;
  std::int64_t particle_count = 0;
  double dt_s = 0.0;
  double rayleigh_time_s = 0.0;
  double rayleigh_fraction = 0.0;
  double wall_time_s = 0.0;  ///< the whole run_drawdown call: setup, loop, run file
  /// The time-stepping loop only (every step with its in-run outputs: load cell, snapshots, checkpoints; not
  /// the case setup, the packing read or the run file), s: comparable to LIGGGHTS' "Loop time".
  double loop_time_s = 0.0;
  int threads = 1;
  double resumed_from_time_s = -1.0;
  double max_rotational_ke_settled_j = 0.0;  ///< largest rotational KE seen while the bed settled
  /// Why the run ended: "flow_time" (time.flow_time_s after the opening) or "discharge_ended" (stop.*).
  std::string stop_reason;
  /// Where the stop criterion first held (stop.snapshot_when_discharged or a stopped run): time after the start,
  /// s, and the wall time of the run up to then, s (this start's part of it on a resumed run); -1 if never.
  double discharge_ended_time_s = -1.0;
  double discharge_ended_wall_s = -1.0;
  LoadCellSeries loadcell;
  std::vector<Snapshot> snapshots;
};

/// Runs the whole job; writes `opt.out_path` (via a .part file) when set. Throws ConfigError, PhysicsError
/// (a guard tripped; the caller may record the run as unstable), IoError or Interrupted.
RunResult run_drawdown(const CaseConfig& c, const RunOptions& opt);

/// Writes a run file that records a run stopped by a guard: case, status "unstable", message.
void write_unstable_run_file(const CaseConfig& c, const std::string& path, const std::string& message, int threads);

}  // namespace dd
