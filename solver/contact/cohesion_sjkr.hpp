#pragma once
/// Simplified JKR cohesion (LIGGGHTS cohesion_model_sjkr / sjkr2): F = CED * A, attractive, contact only.
#include <cmath>

namespace dd::contact {

/// Area of the lens circle of two overlapping spheres, m^2 (centre distance r < R_i + R_j).
inline double sjkr_pair_area(double r, double r_i, double r_j) {
  const double a = (r - r_i - r_j) * (r + r_i - r_j) * (r - r_i + r_j) * (r + r_i + r_j);
  return -M_PI / 4.0 * a / (r * r);  // a < 0 while overlapping
}

/// SJKR2 pair area 2 pi delta (2 R*), m^2.
inline double sjkr2_pair_area(double delta, double r_eff) { return 2.0 * M_PI * delta * 2.0 * r_eff; }

/// Area of the circle cut from a sphere of radius R by a plane at centre distance d < R, m^2.
inline double sjkr_wall_area(double d, double r) { return M_PI * (r * r - d * d); }

/// SJKR2 wall area: the pair formula with R* = R (delta = R - d), m^2.
inline double sjkr2_wall_area(double d, double r) { return sjkr2_pair_area(r - d, r); }

/// Cohesive force magnitude, N (acts towards the partner).
inline double sjkr_force(double ced_j_m3, double area_m2) { return ced_j_m3 * area_m2; }

/// Equilibrium overlap ratio delta/R* of Hertz against SJKR for equal spheres (docs/physics.md):
/// 4/3 E* sqrt(R*) delta^1.5 = CED 2 pi R* delta  =>  delta/R* = (3 pi CED / (2 E*))^2 = 9 pi^2/4 (CED/E*)^2.
/// SJKR2 doubles the area and so quadruples the ratio.
inline double sjkr_equilibrium_overlap_ratio(double ced_j_m3, double e_star, bool sjkr2) {
  const double x = ced_j_m3 / e_star;
  return (sjkr2 ? 4.0 : 1.0) * 9.0 * M_PI * M_PI / 4.0 * x * x;
}

}  // namespace dd::contact
