#pragma once
/// Bridge to the post-processing library (dd_postproc) for the shear and repose angles of a run file.
#include <string>

namespace dd::calib {

struct AngleResult {
  double shear_angle_left_deg, shear_angle_right_deg;  ///< shear zone angles in the upper box, deg; NaN = n/a
  double aor_left_deg, aor_right_deg;                  ///< angles of repose in the lower box, deg; NaN = n/a
};

/// Measures the angles of the final snapshot of `run_h5`.
AngleResult measure_angles(const std::string& run_h5);

}  // namespace dd::calib
