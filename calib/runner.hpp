#pragma once
/// Runs the rows of a planned sweep by spawning the solver CLI (dem-run), resumably:
///   dem-run CASE --set key=value ... --threads T --out DIR/runs/<id>.h5 --quiet
/// Exit codes of dem-run: 0 ok, 2 config error, 3 physics instability (run file written, status "unstable"),
/// anything else (or a signal) = failed. Output of each run goes to DIR/logs/<id>.log.
#include <string>

#include "manifest.hpp"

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
};

/// Default solver: "dem-run" in the folder of the running executable.
std::string default_solver_path();

/// Runs one manifest row now (deletes a stale .part first; writes DIR/runs/<id>.failed on failure).
RowOutcome run_row(const Manifest& m, const ManifestRow& row, const RunOptions& o);
/// Runs every row whose DIR/runs/<id>.h5 does not exist yet, `procs` at a time.
SweepSummary run_sweep(const Manifest& m, const RunOptions& o);

}  // namespace dd::calib
