#pragma once
/// Straight-line fits v = slope * u + intercept used for every surface angle (particles, photos, drums).
#include <cstddef>
#include <vector>

namespace dd::postproc {

/// Result of a line fit. Units are those of u and v (the callers use metres or pixels).
struct LineFit {
  double slope = 0.0;         ///< dv/du
  double intercept = 0.0;     ///< v at u = 0
  double slope_stderr = 0.0;  ///< standard error of the slope from the inlier residuals
  double r2 = 0.0;            ///< coefficient of determination over the inliers
  double rms_residual = 0.0;  ///< rms of the inlier residuals in v
  std::size_t n_points = 0;   ///< points offered to the fit
  std::size_t n_inliers = 0;  ///< points used by the final least-squares step
  double u_min = 0.0;         ///< u range of the inliers (for drawing the fitted segment)
  double u_max = 0.0;
  bool ok = false;            ///< false if fewer than 3 usable points or all u equal
};

/// Ordinary least squares over all points.
LineFit fit_least_squares(const std::vector<double>& u, const std::vector<double>& v);

/// Robust fit: Theil-Sen start (median of pairwise slopes, pairs subsampled deterministically above ~800 points),
/// inliers within max(min_tolerance, k * 1.4826 * MAD) of the line, then least squares on the inliers (twice).
/// Reflections and loose grains become outliers instead of tilting the line.
LineFit fit_robust(const std::vector<double>& u, const std::vector<double>& v, double min_tolerance, double k = 3.0);

/// Angle of a line of slope dv/du from the u axis, degrees in [0, 90].
double slope_angle_deg(double slope);

/// One-sigma uncertainty in degrees of slope_angle_deg given the slope's standard error.
double slope_angle_uncertainty_deg(double slope, double slope_stderr);

}  // namespace dd::postproc
