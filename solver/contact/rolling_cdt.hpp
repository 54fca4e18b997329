#pragma once
/// Constant directional torque rolling resistance (LIGGGHTS rolling_friction cdt; Ai et al. 2011 model A).
#include "core/vec.hpp"

namespace dd::contact {

/// M_r = -mu_r |F_elastic| R* w_r/|w_r|, N m; `w_r` is the relative rolling velocity (torsion removed),
/// `f_elastic` the Hertz elastic force k_n delta.
inline Vec3 rolling_cdt_torque(const Vec3& w_r, double mu_r, double f_elastic, double r_eff) {
  const double w = w_r.norm();
  if (w < 1e-300) return Vec3::Zero();
  return -(mu_r * f_elastic * r_eff / w) * w_r;
}

}  // namespace dd::contact
