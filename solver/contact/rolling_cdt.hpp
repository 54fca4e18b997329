#pragma once
/// Constant directional torque rolling resistance (LIGGGHTS rolling_friction cdt; Ai et al. 2011 model A).
#include "solver/contact/lane_vec.hpp"

namespace dd::contact {

/// M_r = -mu_r |F_elastic| R* w_r/|w_r|, N m; `w_r` is the relative rolling velocity (torsion removed),
/// `f_elastic` the Hertz elastic force k_n delta.
DD_INLINE L3 rolling_cdt_torque(const L3& w_r, double mu_r, double f_elastic, double r_eff) {
  const double w = norm(w_r);
  const L3 m = -(mu_r * f_elastic * r_eff / w) * w_r;
  return select(w < 1e-300, L3{0.0, 0.0, 0.0}, m);
}
inline Vec3 rolling_cdt_torque(const Vec3& w_r, double mu_r, double f_elastic, double r_eff) {
  return vec(rolling_cdt_torque(lane(w_r), mu_r, f_elastic, r_eff));
}

}  // namespace dd::contact
