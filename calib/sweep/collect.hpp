#pragma once
/// Builds the results table (DIR/results.csv) from the run files of a sweep. Every manifest row gives one row:
/// a run file's /summary attrs give status, mass loss and flow state; a row without run file is "failed".
#include <string>
#include <vector>

#include "calib/sweep/manifest.hpp"
#include "calib/table/angles_bridge.hpp"
#include "calib/table/results_table.hpp"

namespace dd::calib {

/// /summary attributes of a run file (docs/coordinates-and-run-file.md).
struct RunSummary {
  std::string status = "ok", message, flow_state;
  double mass_loss_kg = 0;
};
/// Throws RunError naming the file when it cannot be read or lacks mass_loss_kg / flow_state, or is so damaged that
/// libhdf5 crashes on it (read in a child process first).
RunSummary read_summary(const std::string& run_h5);
/// Whether a sweep may take `run_h5` as done: a regular file whose /summary reads (read_summary). A run file that
/// does not open (truncated, damaged, a leftover of a full disk) counts as missing and is run again.
bool run_file_usable(const std::string& run_h5);

/// Discharge rate of the upper box, kg/s: with L the mass lost from the first sample at or after `t_open_s` to the
/// last sample, the mean rate between the times the loss crosses 0.2 L and 0.8 L (linear interpolation between
/// samples). The middle of the discharge, as a load cell under the box would give it, without the start-up
/// transient and the tail. NaN when L <= 0, the series is shorter than 2 samples, or the crossings coincide.
double discharge_rate_kg_s(const std::vector<double>& time_s, const std::vector<double>& mass_upper_kg,
                           double t_open_s);
/// discharge_rate_kg_s of a run file's /loadcell series (t_open from /metadata flap_open_time_s); NaN when the file
/// has no load-cell series. Throws RunError on an unreadable file.
double read_discharge_rate(const std::string& run_h5);

std::vector<RunRecord> collect(const Manifest& m, const AngleOptions& angles = {});
/// collect() and write DIR/results.csv and DIR/results.h5 (results_h5.hpp); returns the rows.
std::vector<RunRecord> collect_to_csv(const Manifest& m, const AngleOptions& angles = {});

}  // namespace dd::calib
