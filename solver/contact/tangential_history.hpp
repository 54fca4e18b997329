#pragma once
/// Mindlin tangential spring with history and a Coulomb cap (LIGGGHTS tangential_model_history).
#include <cmath>

#include "core/vec.hpp"

namespace dd::contact {

/// k_t = 8 G* sqrt(R* delta), N/m.
inline double tangential_stiffness(double g_star, double r_eff, double delta) {
  return 8.0 * g_star * std::sqrt(r_eff * delta);
}

/// Updates the shear displacement `shear` (m) of one contact and returns the tangential force on i, N.
/// `v_t`: relative tangential velocity of the contact points (i minus j), `limit`: mu |F_n| (N).
/// The old displacement is projected onto the current tangent plane without rescaling (as LIGGGHTS does).
/// While sliding the force is capped at `limit`, the displacement set to -F_t/k_t, and no damping acts.
DD_INLINE Vec3 tangential_history_force(Vec3& shear, const Vec3& n, const Vec3& v_t, double dt, double k_t,
                                     double gamma_t, double limit) {
  shear -= shear.dot(n) * n;
  shear += v_t * dt;
  Vec3 f = -k_t * shear;
  const double f_abs = f.norm();
  if (f_abs > limit) {
    // shear = -f/k_t after the cap, i.e. the displacement scaled like the force (no division by k_t).
    const double scale = limit / f_abs;
    f *= scale;
    shear *= scale;
    return f;
  }
  return f - gamma_t * v_t;
}

}  // namespace dd::contact
