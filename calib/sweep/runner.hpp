#pragma once
/// Runs the rows of a planned sweep by spawning the solver CLI (dem-run), resumably:
///   dem-run CASE --set key=value ... --threads T --out DIR/runs/<id>.h5 --quiet
/// Exit codes of dem-run: 0 ok, 2 config error, 3 physics instability (run file written, status "unstable"),
/// anything else (or a signal) = failed. Output of each run goes to DIR/logs/<id>.log.
#include <string>

#include "calib/sweep/manifest.hpp"

namespace dd::calib {

struct RunOptions {
  std::string solver;  ///< path of dem-run
  int procs = 1;       ///< concurrent runs
  int threads = 1;     ///< --threads of each run
  int max_runs = -1;   ///< start at most this many runs, then stop (-1: all)
  bool progress = true;  ///< progress lines on stderr
};

enum class RowOutcome { ok, unstable, config_error, failed, skipped };

struct SweepSummary {
  int total = 0, skipped = 0, ok = 0, unstable = 0, failed = 0, remaining = 0;
  int busy = 0;  ///< rows another runner was running (their lock was held), left to it
};

/// Default solver: "dem-run" in the folder of the running executable.
std::string default_solver_path();

/// Runs one manifest row now (deletes a stale .part first; writes DIR/runs/<id>.failed on failure). Returns
/// skipped when another runner holds the row's lock (DIR/locks/<id>.lock) or its run file is already usable.
/// SIGINT, SIGTERM or SIGHUP while it runs: the run is ended too (SIGTERM to its process group) and dd::Interrupted
/// thrown.
RowOutcome run_row(const Manifest& m, const ManifestRow& row, const RunOptions& o);
/// Runs every row without a usable run file (run_file_usable: one that does not open counts as missing), `procs`
/// at a time. Each run holds its row's lock (flock on DIR/locks/<id>.lock), so two runners on one sweep never run
/// a row twice at once: a locked row is left to the other runner (SweepSummary::busy). Each child leads its own
/// process group and dies with this process; a stop signal ends the runs in progress and throws dd::Interrupted.
SweepSummary run_sweep(const Manifest& m, const RunOptions& o);

}  // namespace dd::calib
