#include "postproc/drawdown/drawdown_fit.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "postproc/errors.hpp"
#include "postproc/fit/line_fit.hpp"

namespace dd::postproc {

namespace {

constexpr std::size_t kMinFitPoints = 4;
constexpr double kCrestTolerance = 0.02;  ///< points within 2 % of the heap height of its top form the crest

LineFit do_fit(const std::vector<double>& u, const std::vector<double>& v, double tol, bool robust) {
  return robust ? fit_robust(u, v, tol) : fit_least_squares(u, v);
}

/// Crater wall: fit x = a z + b to the points of one side within the fitted height range.
/// Crater depth: wall top (highest surface on the side) minus the lowest surface next to the slot (0 if the
/// slot region holds no material at all, as after free flow).
SideAngle fit_crater_side(const std::vector<Eigen::Vector2d>& wall, const std::vector<Eigen::Vector2d>& tops,
                          Side side, double resolution_m, const ApparatusGeometry& geo, const FitOptions& opt) {
  SideAngle out;
  out.quantity = Quantity::shear;
  out.side = side;
  const double half_slot = 0.5 * geo.slot_width_m;
  const double near_slot = half_slot + std::max(3.0 * resolution_m, 0.1 * (0.5 * geo.upper_width_m - half_slot));
  double top = -1e300, bottom = 1e300;
  for (const auto& p : tops) {
    const bool on_side = side == Side::left ? p.x() < 0.0 : p.x() > 0.0;
    if (on_side) top = std::max(top, p.y());
    if (std::abs(p.x()) <= near_slot) bottom = std::min(bottom, p.y());
  }
  if (top < -1e299 || wall.empty()) {
    out.flag = "no_crater";
    return out;
  }
  bottom = std::clamp(bottom, 0.0, top);
  const double depth = top - bottom;
  if (depth < opt.min_crater_depth_fraction * top) {
    out.flag = "no_crater";
    return out;
  }
  std::vector<double> u, v;
  for (const auto& p : wall) {
    if (p.y() < bottom + opt.range_lo * depth || p.y() > bottom + opt.range_hi * depth) continue;
    u.push_back(p.y());
    v.push_back(p.x());
    out.fitted_points_m.push_back(p);
  }
  const LineFit f = do_fit(u, v, resolution_m, opt.robust);
  if (!f.ok || f.n_inliers < kMinFitPoints) {
    out.flag = "too_few_points";
    return out;
  }
  out.angle_deg = 90.0 - slope_angle_deg(f.slope);
  out.uncertainty_deg = slope_angle_uncertainty_deg(f.slope, f.slope_stderr);
  out.r2 = f.r2;
  out.n_points = f.n_inliers;
  out.segment_a_m = {f.slope * f.u_min + f.intercept, f.u_min};
  out.segment_b_m = {f.slope * f.u_max + f.intercept, f.u_max};
  return out;
}

/// Heap side: fit z = m x + c within the fitted height range (or to the whole side for a tiny heap).
SideAngle fit_heap_side(const std::vector<Eigen::Vector2d>& side_pts, double crest_z, double floor_z, Side side,
                        double resolution_m, const FitOptions& opt) {
  SideAngle out;
  out.quantity = Quantity::aor;
  out.side = side;
  if (side_pts.empty()) {
    out.flag = "too_few_points";
    return out;
  }
  double toe = 1e300;
  for (const auto& p : side_pts) toe = std::min(toe, p.y());
  const double height = crest_z - toe;
  const bool tiny = crest_z - floor_z < opt.min_heap_height_m;
  std::vector<double> u, v;
  for (const auto& p : side_pts) {
    if (!tiny && (p.y() < toe + opt.range_lo * height || p.y() > toe + opt.range_hi * height)) continue;
    u.push_back(p.x());
    v.push_back(p.y());
    out.fitted_points_m.push_back(p);
  }
  const LineFit f = tiny ? fit_least_squares(u, v) : do_fit(u, v, resolution_m, opt.robust);
  if (tiny) out.flag = "heap_too_small";
  if (!f.ok || f.n_inliers < kMinFitPoints) {
    if (!tiny) out.flag = "too_few_points";
    if (tiny) {  // arching: nothing to fit, the heap is flat by definition
      out.angle_deg = 0.0;
      out.uncertainty_deg = 0.0;
    }
    return out;
  }
  out.angle_deg = slope_angle_deg(f.slope);
  out.uncertainty_deg = slope_angle_uncertainty_deg(f.slope, f.slope_stderr);
  out.r2 = f.r2;
  out.n_points = f.n_inliers;
  out.segment_a_m = {f.u_min, f.slope * f.u_min + f.intercept};
  out.segment_b_m = {f.u_max, f.slope * f.u_max + f.intercept};
  return out;
}

}  // namespace

const char* to_string(Quantity q) { return q == Quantity::shear ? "shear" : "aor"; }
const char* to_string(Side s) { return s == Side::left ? "left" : "right"; }

void FitOptions::validate() const {
  std::ostringstream bad;
  if (!(range_lo >= 0.0 && range_lo < range_hi && range_hi <= 1.0)) {
    bad << "fit range = " << range_lo << "," << range_hi << " must satisfy 0 <= lo < hi <= 1 (fractions of height)";
  } else if (!(min_heap_height_m >= 0.0)) {
    bad << "min_heap_height_m = " << min_heap_height_m << " must be >= 0 m";
  } else if (!(min_crater_depth_fraction >= 0.0 && min_crater_depth_fraction < 1.0)) {
    bad << "min_crater_depth_fraction = " << min_crater_depth_fraction << " outside [0, 1)";
  }
  if (!bad.str().empty()) throw InputError("options", bad.str());
}

const SideAngle& DrawdownAngles::get(Quantity q, Side s) const {
  for (const auto& a : sides) {
    if (a.quantity == q && a.side == s) return a;
  }
  throw std::logic_error("DrawdownAngles::get: side not present");
}

DrawdownAngles fit_drawdown(const DrawdownProfiles& prof, const ApparatusGeometry& geo, const FitOptions& opt) {
  opt.validate();
  DrawdownAngles out;
  out.sides.push_back(fit_crater_side(prof.crater_left, prof.upper_tops, Side::left, prof.resolution_m, geo, opt));
  out.sides.push_back(fit_crater_side(prof.crater_right, prof.upper_tops, Side::right, prof.resolution_m, geo, opt));

  const double floor_z = geo.lower_floor_z_m();
  double crest_z = floor_z;
  for (const auto& p : prof.heap) crest_z = std::max(crest_z, p.y());
  std::vector<double> crest_x;
  for (const auto& p : prof.heap) {
    if (p.y() >= crest_z - kCrestTolerance * std::max(crest_z - floor_z, 1e-9)) crest_x.push_back(p.x());
  }
  double x_crest = 0.0;
  if (!crest_x.empty()) {
    std::sort(crest_x.begin(), crest_x.end());
    x_crest = crest_x[crest_x.size() / 2];
  }
  if (crest_z - floor_z < opt.min_heap_height_m) x_crest = 0.0;  // flat layer: split at the slot centre
  std::vector<Eigen::Vector2d> left, right;
  for (const auto& p : prof.heap) (p.x() < x_crest ? left : right).push_back(p);
  out.sides.push_back(fit_heap_side(left, crest_z, floor_z, Side::left, prof.resolution_m, opt));
  out.sides.push_back(fit_heap_side(right, crest_z, floor_z, Side::right, prof.resolution_m, opt));
  return out;
}

}  // namespace dd::postproc
