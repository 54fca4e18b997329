#pragma once
/// Shear angle (crater walls in the upper box) and angle of repose (heap in the lower box), each side, from
/// DrawdownProfiles. Angles in degrees from horizontal, positive.
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "postproc/drawdown/drawdown_profiles.hpp"
#include "solver/geometry/apparatus_geometry.hpp"

namespace dd::postproc {

enum class Quantity { shear, aor };
enum class Side { left, right };
const char* to_string(Quantity q);  ///< "shear" or "aor"
const char* to_string(Side s);      ///< "left" or "right"

/// Options of the slope fit.
struct FitOptions {
  double range_lo = 0.2;  ///< fitted part of the local heap/crater height, fraction from its toe/bottom
  double range_hi = 0.8;  ///< ... up to this fraction (drops the rounded crest and the toe)
  double min_heap_height_m = 0.015;   ///< heap crest above the lower floor below this: flag heap_too_small
  double min_crater_depth_fraction = 0.25;  ///< crater shallower than this fraction of its wall top: no_crater
  bool robust = true;  ///< Theil-Sen + inlier least squares (true) or plain least squares (false)
  void validate() const;  ///< throws InputError naming the bad value
};

/// One fitted side.
struct SideAngle {
  Quantity quantity = Quantity::shear;
  Side side = Side::left;
  double angle_deg = std::numeric_limits<double>::quiet_NaN();        ///< from horizontal, [0, 90]
  double uncertainty_deg = std::numeric_limits<double>::quiet_NaN();  ///< one sigma, from the fit residuals
  double r2 = std::numeric_limits<double>::quiet_NaN();
  std::size_t n_points = 0;  ///< points used in the final fit
  std::string flag;          ///< "" or heap_too_small, no_crater, too_few_points
  Eigen::Vector2d segment_a_m{0, 0}, segment_b_m{0, 0};  ///< ends of the fitted line over the fitted range (x, z)
  std::vector<Eigen::Vector2d> fitted_points_m;           ///< points offered to the fit (x, z)
  bool valid() const { return angle_deg == angle_deg; }
};

struct DrawdownAngles {
  std::vector<SideAngle> sides;  ///< shear left, shear right, aor left, aor right
  const SideAngle& get(Quantity q, Side s) const;
};

/// Fits both quantities on both sides.
DrawdownAngles fit_drawdown(const DrawdownProfiles& profiles, const ApparatusGeometry& geometry,
                            const FitOptions& options);

}  // namespace dd::postproc
