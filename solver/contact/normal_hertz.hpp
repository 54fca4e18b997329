#pragma once
/// Hertz normal force with restitution damping (LIGGGHTS normal_model_hertz; Johnson 1985 eq. 4.22-4.23).
#include <cmath>

#include "solver/core/vec.hpp"

namespace dd::contact {

struct HertzStiffness {
  double root;     ///< sqrt(R* delta), m (the tangential stiffness reuses it)
  double k_n;      ///< 4/3 E* sqrt(R* delta), N/m (secant stiffness: F = k_n delta)
  double s_n;      ///< 2 E* sqrt(R* delta), N/m (tangent stiffness)
  double gamma_n;  ///< -2 sqrt(5/6) beta sqrt(S_n m*), kg/s (>= 0 because beta <= 0)
};

/// One source for the scalar law and the batch kernel (contact_law.hpp contact_kernel).
DD_INLINE HertzStiffness hertz_stiffness(double e_star, double r_eff, double m_eff, double beta, double delta) {
  const double root = std::sqrt(r_eff * delta);
  const double s_n = 2.0 * e_star * root;
  return {root, 4.0 / 3.0 * e_star * root, s_n, -2.0 * std::sqrt(5.0 / 6.0) * beta * std::sqrt(s_n * m_eff)};
}

/// Normal force magnitude along n (positive = repulsive), N. `v_n` = (v_i - v_j).n, negative while approaching.
/// Not clipped: the damped force may turn attractive near separation, as in LIGGGHTS.
DD_INLINE double hertz_normal_force(const HertzStiffness& k, double delta, double v_n) {
  return k.k_n * delta - k.gamma_n * v_n;
}

/// Elastic energy stored in a Hertz contact, J: U = 8/15 E* sqrt(R*) delta^(5/2).
inline double hertz_energy(double e_star, double r_eff, double delta) {
  return 8.0 / 15.0 * e_star * std::sqrt(r_eff) * std::pow(delta, 2.5);
}

}  // namespace dd::contact
