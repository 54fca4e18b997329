#pragma once
/// The results table of a sweep (one row per run), as written by `dem-sweep collect` and read by `dem-iso`.
/// Column names and units: docs/calibration.md "Results table".
#include <limits>
#include <string>
#include <vector>

namespace dd::io {
class OutputSet;
}

namespace dd::calib {

enum class RunStatus { ok, unstable, failed };
RunStatus parse_status(const std::string& s, const std::string& file);
const char* to_string(RunStatus s);

struct RunRecord {
  std::string run_id;
  RunStatus status = RunStatus::failed;
  double slot_width_m = 0;           ///< opening, m
  double friction_pp = 0;            ///< mu_pp, particle-particle sliding friction, -
  double rolling_friction = 0;       ///< mu_r, rolling friction coefficient, -
  double ced_j_m3 = 0;               ///< cohesion energy density, J/m^3
  double aed_j_m3 = 0;               ///< adhesion energy density (particle-wall), J/m^3
  double mass_loss_kg = 0;           ///< mass that left the upper box, kg
  double shear_angle_left_deg = 0;   ///< NaN when not measured
  double shear_angle_right_deg = 0;  ///< NaN when not measured
  double aor_left_deg = 0;           ///< angle of repose in the lower box, deg
  double aor_right_deg = 0;
  bool arching = false;              ///< flow_state == "arching"
  std::string message;
  std::string angle_flags;           ///< postproc fit flags, e.g. "aor_left:heap_too_small" (optional column)
  /// Discharge rate from the load-cell series: mean rate between 20 % and 80 % of the final mass loss, kg/s
  /// (optional column; NaN when there is no flow or no series).
  double flow_rate_kg_s = std::numeric_limits<double>::quiet_NaN();
};

/// Column names in table order (the required ones); `angle_flags` and `flow_rate_kg_s` follow them and are
/// optional on reading (tables written before they existed).
const std::vector<std::string>& results_columns();

/// Reads a results CSV; throws InputError naming the file, line and column of a bad value or missing column.
/// Numeric fields may be empty or "nan" (read as NaN).
std::vector<RunRecord> read_results_csv(const std::string& path);
/// Writes the table (checked, atomically); with `outputs`, only stages it there.
void write_results_csv(const std::string& path, const std::vector<RunRecord>& rows,
                       dd::io::OutputSet* outputs = nullptr);

/// Mean of left and right, ignoring a NaN side; NaN when both are NaN.
double mean_of_sides(double left, double right);

}  // namespace dd::calib
