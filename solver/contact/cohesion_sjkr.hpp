#pragma once
/// Simplified JKR cohesion (LIGGGHTS cohesion_model_sjkr / sjkr2): F = CED * A, attractive, contact only.
#include <cmath>

#include "solver/contact/cohesion_model.hpp"

namespace dd::contact {

/// Area of the lens circle of two overlapping spheres, m^2 (centre distance r < R_i + R_j).
DD_INLINE double sjkr_pair_area(double r, double r_i, double r_j) {
  const double a = (r - r_i - r_j) * (r + r_i - r_j) * (r - r_i + r_j) * (r + r_i + r_j);
  return -M_PI / 4.0 * a / (r * r);  // a < 0 while overlapping
}

/// SJKR2 pair area 2 pi delta (2 R*), m^2.
DD_INLINE double sjkr2_pair_area(double delta, double r_eff) { return 2.0 * M_PI * delta * 2.0 * r_eff; }

/// Area of the circle cut from a sphere of radius R by a plane at centre distance d < R, m^2.
DD_INLINE double sjkr_wall_area(double d, double r) { return M_PI * (r * r - d * d); }

/// SJKR2 wall area: the pair formula with R* = R (delta = R - d), m^2.
DD_INLINE double sjkr2_wall_area(double d, double r) { return sjkr2_pair_area(r - d, r); }

/// Cohesive force magnitude, N (acts towards the partner).
DD_INLINE double sjkr_force(double ced_j_m3, double area_m2) { return ced_j_m3 * area_m2; }

/// SJKR: F_coh = CED A with the lens area A of the two spheres (AED and the cut circle at walls).
struct SjkrCohesion {
  static constexpr const char* kName = "sjkr";
  static constexpr Reach kReach = Reach::kContact;
  static constexpr bool kState = false;
  static constexpr bool kBatch = true;
  static constexpr bool kForce = true;
  using Wall = SjkrCohesion;
  DD_INLINE static double pair_area(double dist, double r_i, double r_j, double, double) {
    return sjkr_pair_area(dist, r_i, r_j);
  }
  DD_INLINE static double wall_area(double d, double r) { return sjkr_wall_area(d, r); }
  DD_INLINE static NormalTerms terms(const PairConstants& pc, double k_n, double delta, double area, double&) {
    return {k_n * delta, sjkr_force(pc.ced_j_m3, area)};
  }
};

/// SJKR2: the area 2 pi delta (2 R*) (LIGGGHTS sjkr2).
struct Sjkr2Cohesion {
  static constexpr const char* kName = "sjkr2";
  static constexpr Reach kReach = Reach::kContact;
  static constexpr bool kState = false;
  static constexpr bool kBatch = true;
  static constexpr bool kForce = true;
  using Wall = Sjkr2Cohesion;
  DD_INLINE static double pair_area(double, double, double, double delta, double r_eff) {
    return sjkr2_pair_area(delta, r_eff);
  }
  DD_INLINE static double wall_area(double d, double r) { return sjkr2_wall_area(d, r); }
  DD_INLINE static NormalTerms terms(const PairConstants& pc, double k_n, double delta, double area, double&) {
    return {k_n * delta, sjkr_force(pc.ced_j_m3, area)};
  }
};

/// Equilibrium overlap ratio delta/R* of Hertz against SJKR for equal spheres (docs/physics.md):
/// 4/3 E* sqrt(R*) delta^1.5 = CED 2 pi R* delta  =>  delta/R* = (3 pi CED / (2 E*))^2 = 9 pi^2/4 (CED/E*)^2.
/// SJKR2 doubles the area and so quadruples the ratio.
inline double sjkr_equilibrium_overlap_ratio(double ced_j_m3, double e_star, bool sjkr2) {
  const double x = ced_j_m3 / e_star;
  return (sjkr2 ? 4.0 : 1.0) * 9.0 * M_PI * M_PI / 4.0 * x * x;
}

}  // namespace dd::contact
