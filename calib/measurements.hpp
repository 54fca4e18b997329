#pragma once
/// The experiment to calibrate against (TOML; format in docs/calibration.md "Measurement file").
#include <optional>
#include <string>
#include <vector>

namespace dd::calib {

enum class Observable { mass_loss, shear_angle, aor };
constexpr Observable kObservables[] = {Observable::mass_loss, Observable::shear_angle, Observable::aor};
/// TOML key and report name: "mass_loss_kg", "shear_angle_deg", "aor_deg".
const char* key_of(Observable o);
/// Label for plots, with unit: "mass loss (kg)" etc.
const char* label_of(Observable o);

struct Target {
  Observable observable = Observable::mass_loss;
  double mean = 0;      ///< measured mean, unit of the observable
  double half_width = 0;  ///< band is |sim - mean| <= half_width, same unit
  bool use = true;      ///< false: reported but not a constraint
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
