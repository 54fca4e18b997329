#pragma once
/// Mixing rules of Hertz-Mindlin contacts as LIGGGHTS 3.8 defines them (docs/physics.md).
#include <cmath>

#include "solver/case/case_config.hpp"

namespace dd::contact {

/// E* = 1/((1-nu_i^2)/E_i + (1-nu_j^2)/E_j), Pa.
inline double effective_youngs_modulus(double e_i, double nu_i, double e_j, double nu_j) {
  return 1.0 / ((1.0 - nu_i * nu_i) / e_i + (1.0 - nu_j * nu_j) / e_j);
}

/// G* = 1/(2(2-nu_i)(1+nu_i)/E_i + 2(2-nu_j)(1+nu_j)/E_j), Pa.
inline double effective_shear_modulus(double e_i, double nu_i, double e_j, double nu_j) {
  return 1.0 / (2.0 * (2.0 - nu_i) * (1.0 + nu_i) / e_i + 2.0 * (2.0 - nu_j) * (1.0 + nu_j) / e_j);
}

/// beta = ln(e)/sqrt(ln(e)^2 + pi^2); 0 for e = 1 (no damping).
inline double damping_beta(double restitution) {
  if (restitution >= 1.0) return 0.0;
  const double l = std::log(restitution);
  return l / std::sqrt(l * l + M_PI * M_PI);
}

/// The inverse of damping_beta, for calibration: e = exp(beta*pi/sqrt(1-beta^2)).
inline double restitution_from_beta(double beta) { return std::exp(beta * M_PI / std::sqrt(1.0 - beta * beta)); }

/// R* = R_i R_j/(R_i+R_j); a wall is r_j = infinity, i.e. R* = R_i.
inline double effective_radius(double r_i, double r_j) { return r_i * r_j / (r_i + r_j); }
inline double effective_mass(double m_i, double m_j) { return m_i * m_j / (m_i + m_j); }

/// Rayleigh time of a sphere, s: t_R = pi R sqrt(rho/G)/(0.1631 nu + 0.8766), G = E/(2(1+nu))
/// (LIGGGHTS fix check/timestep/gran).
inline double rayleigh_time(double radius_m, double density_kg_m3, double youngs_pa, double poisson) {
  const double shear = youngs_pa / (2.0 * (1.0 + poisson));
  return M_PI * radius_m * std::sqrt(density_kg_m3 / shear) / (0.1631 * poisson + 0.8766);
}

/// Constant part of one contact family (particle-particle or particle-wall k): computed once at setup.
struct PairConstants {
  double e_star = 0.0;        ///< Pa
  double g_star = 0.0;        ///< Pa
  double beta = 0.0;          ///< from restitution, <= 0
  double friction = 0.0;      ///< mu (sliding)
  double rolling_friction = 0.0;  ///< mu_r
  double rolling_damping = 0.0;   ///< eta_r (EPSD)
  double ced_j_m3 = 0.0;      ///< CED (pairs) or AED (walls)
  /// EPSD/EPSD2 memory (contact.rolling_history); the accumulated rotation unless the case says otherwise.
  RollingHistory rolling_history = RollingHistory::kRotation;
  /// w of the rolling limit mu_r R* (F + w F_coh) (contact.rolling_cohesion_weight; 0 = base model).
  double rolling_cohesion_weight = 0.0;
  /// Luding's contact (contact/cohesion_luding.hpp): loading, unloading and adhesion stiffness k1, k2, kc, N/m.
  double luding_k1_n_m = 0.0;
  double luding_k2_n_m = 0.0;
  double luding_kc_n_m = 0.0;
  /// kappa of the consolidation-dependent cohesion (contact/cohesion_consolidation.hpp; 0 = SJKR).
  double consolidation_coefficient = 0.0;
};

}  // namespace dd::contact
