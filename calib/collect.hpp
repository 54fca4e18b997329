#pragma once
/// Builds the results table (DIR/results.csv) from the run files of a sweep. Every manifest row gives one row:
/// a run file's /summary attrs give status, mass loss and flow state; a row without run file is "failed".
#include <string>
#include <vector>

#include "angles_bridge.hpp"
#include "manifest.hpp"
#include "results_table.hpp"

namespace dd::calib {

/// /summary attributes of a run file (docs/coordinates-and-run-file.md).
struct RunSummary {
  std::string status = "ok", message, flow_state;
  double mass_loss_kg = 0;
};
/// Throws RunError naming the file when it cannot be read or lacks mass_loss_kg / flow_state.
RunSummary read_summary(const std::string& run_h5);

std::vector<RunRecord> collect(const Manifest& m, const AngleOptions& angles = {});
/// collect() and write DIR/results.csv and DIR/results.h5 (results_h5.hpp); returns the rows.
std::vector<RunRecord> collect_to_csv(const Manifest& m, const AngleOptions& angles = {});

}  // namespace dd::calib
