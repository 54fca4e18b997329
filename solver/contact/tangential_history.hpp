#pragma once
/// Mindlin tangential spring with history and a Coulomb cap (LIGGGHTS tangential_model_history).
#include <cmath>

#include "solver/contact/lane_vec.hpp"

namespace dd::contact {

/// k_t = 8 G* sqrt(R* delta), N/m; `root` = sqrt(R* delta) (HertzStiffness::root).
DD_INLINE double tangential_stiffness_from_root(double g_star, double root) { return 8.0 * g_star * root; }
inline double tangential_stiffness(double g_star, double r_eff, double delta) {
  return tangential_stiffness_from_root(g_star, std::sqrt(r_eff * delta));
}

/// gamma_t = -2 sqrt(5/6) beta sqrt(k_t m*), kg/s.
DD_INLINE double tangential_damping(double beta, double k_t, double m_eff) {
  return -2.0 * std::sqrt(5.0 / 6.0) * beta * std::sqrt(k_t * m_eff);
}

/// Updates the shear displacement `shear` (m) of one contact and returns the tangential force on i, N.
/// `v_t`: relative tangential velocity of the contact points (i minus j), `limit`: mu |F_n| (N).
/// The old displacement is projected onto the current tangent plane without rescaling (as LIGGGHTS does).
/// While sliding the force is capped at `limit`, the displacement set to -F_t/k_t, and no damping acts.
DD_INLINE L3 tangential_history_force(L3& shear, const L3& n, const L3& v_t, double dt, double k_t, double gamma_t,
                                      double limit) {
  shear = tangential_part(shear, n);
  shear = shear + v_t * dt;
  const L3 f = -k_t * shear;
  const double f_abs = norm(f);
  const bool slide = f_abs > limit;
  // shear = -f/k_t after the cap, i.e. the displacement scaled like the force (no division by k_t).
  const double scale = limit / f_abs;
  shear = select(slide, shear * scale, shear);
  return select(slide, f * scale, f - gamma_t * v_t);
}

/// The same on Eigen vectors.
inline Vec3 tangential_history_force(Vec3& shear, const Vec3& n, const Vec3& v_t, double dt, double k_t,
                                     double gamma_t, double limit) {
  L3 s = lane(shear);
  const L3 f = tangential_history_force(s, lane(n), lane(v_t), dt, k_t, gamma_t, limit);
  shear = vec(s);
  return vec(f);
}

}  // namespace dd::contact
