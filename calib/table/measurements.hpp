#pragma once
/// The experiment to calibrate against (TOML; format in docs/calibration.md "Measurement file").
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace dd::calib {

/// flow_rate: discharge rate of the upper box from its load cells (the paper's rig stands on load cells, section 2).
enum class Observable { mass_loss, shear_angle, aor, flow_rate };
constexpr Observable kObservables[] = {Observable::mass_loss, Observable::shear_angle, Observable::aor,
                                       Observable::flow_rate};
/// TOML key and report name: "mass_loss_kg", "shear_angle_deg", "aor_deg", "flow_rate_kg_s".
const char* key_of(Observable o);
/// Label for plots, with unit: "mass loss (kg)" etc.
const char* label_of(Observable o);

struct Target {
  Observable observable = Observable::mass_loss;
  double mean = 0;      ///< measured mean, unit of the observable
  double half_width = 0;  ///< band is |sim - mean| <= half_width, same unit
  bool use = true;      ///< false: reported but not a constraint
  /// Scatter of the repeated experiments (sample standard deviation, unit of the observable) and how many there
  /// were; NaN / 0 when the file does not give them (keys rep_std, reps). Used by dem-diagnose.
  double rep_std = std::numeric_limits<double>::quiet_NaN();
  int reps = 0;
};

struct OpeningMeasurement {
  double slot_width_m = 0;
  bool arched = false;  ///< the experiment arched at this opening
  std::vector<Target> targets;
};

struct Measurements {
  std::string source;
  double rel_tol = 0.10;  ///< default band half-width as a fraction of |mean|
  std::vector<OpeningMeasurement> openings;
};

/// Parses the measurement file. `rel_tol_override` (when set) replaces [band].rel_tol for every target that
/// does not give its own `tol`, `tol_rel` or `std`. Throws InputError with file and key.
Measurements read_measurements(const std::string& path, std::optional<double> rel_tol_override = {});

}  // namespace dd::calib
