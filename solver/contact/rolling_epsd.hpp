#pragma once
/// Elastic-plastic spring-dashpot rolling resistance (LIGGGHTS rolling_friction epsd; Ai et al. 2011 model C;
/// Wensrich & Katterfeld 2012).
#include <cmath>

#include "solver/contact/lane_vec.hpp"

namespace dd::contact {

/// EPSD rolling stiffness k_r = 2.25 k_n mu_r^2 R*^2, N m/rad (Iwashita & Oda 1998 via Ai et al. 2011).
DD_INLINE double epsd_rolling_stiffness(double k_n, double mu_r, double r_eff) {
  return 2.25 * k_n * mu_r * mu_r * r_eff * r_eff;
}

/// Rolling inertia I_r = 1.4 (m_i R_i^2)(m_j R_j^2)/(m_i R_i^2 + m_j R_j^2), kg m^2; a wall: 1.4 m_i R_i^2.
inline double rolling_inertia(double m_i, double r_i, double m_j, double r_j) {
  const double a = m_i * r_i * r_i;
  const double b = m_j * r_j * r_j;
  return 1.4 * a * b / (a + b);
}
inline double rolling_inertia_wall(double m_i, double r_i) { return 1.4 * m_i * r_i * r_i; }

/// Incremental rolling spring with a plastic limit storing the torque (history, N m): incremented by
/// -k_r w_r dt and capped at `limit` = mu_r R* |F_n|; below the limit the viscous torque -damping_coeff w_r is
/// added (EPSD: damping_coeff = eta_r 2 sqrt(I_r k_r); EPSD2: 0). Returns the torque on particle i, N m.
/// `project`: remove the component of the stored torque along the current normal n first. LIGGGHTS 3.8
/// (rolling_model_epsd2.h calcRollTorque) does not: as the contact normal turns, part of the stored torque ends
/// up along n, a torsion torque that no later increment (tangential only) reduces; it spins the two particles
/// against each other about n and pumps rotational energy into a settled cohesive bed (docs/liggghts.md,
/// "Energy"). Compatibility and diagnosis only.
DD_INLINE L3 rolling_spring_torque(L3& torque, const L3& n, const L3& w_r, double dt, double k_r, double limit,
                                   double damping_coeff, bool project) {
  if (project) torque = tangential_part(torque, n);
  torque = torque - (k_r * dt) * w_r;
  const double m = norm(torque);
  const bool slide = m > limit;
  const L3 capped = torque * (limit / m);
  const L3 damped = torque - damping_coeff * w_r;
  torque = select(slide, capped, torque);
  return select(slide, capped, damped);
}

/// The same spring storing the accumulated relative rotation `rotation` (history, rad) instead of the torque:
/// projected onto the tangent plane, incremented by w_r dt; the elastic torque is -k_r rotation with the
/// current stiffness, so it vanishes whenever the rotation returns to zero, whatever k_r did meanwhile. At the
/// limit the torque is capped at `limit` and the rotation set to -M/k_r (plastic slip; no damping), as the
/// tangential history of tangential_history.hpp does. Returns the torque on particle i, N m.
DD_INLINE L3 rolling_spring_torque_from_rotation(L3& rotation, const L3& n, const L3& w_r, double dt, double k_r,
                                                 double limit, double damping_coeff) {
  rotation = tangential_part(rotation, n);
  rotation = rotation + dt * w_r;
  const L3 torque = -k_r * rotation;
  const double m = norm(torque);
  const bool slide = m > limit;
  const double scale = limit / m;  // rotation = -torque/k_r after the cap: scaled like the torque
  rotation = select(slide, rotation * scale, rotation);
  return select(slide, torque * scale, torque - damping_coeff * w_r);
}

/// The two springs on Eigen vectors.
inline Vec3 rolling_spring_torque(Vec3& torque, const Vec3& n, const Vec3& w_r, double dt, double k_r, double limit,
                                  double damping_coeff, bool project) {
  L3 t = lane(torque);
  const L3 m = rolling_spring_torque(t, lane(n), lane(w_r), dt, k_r, limit, damping_coeff, project);
  torque = vec(t);
  return vec(m);
}
inline Vec3 rolling_spring_torque_from_rotation(Vec3& rotation, const Vec3& n, const Vec3& w_r, double dt, double k_r,
                                                double limit, double damping_coeff) {
  L3 r = lane(rotation);
  const L3 m = rolling_spring_torque_from_rotation(r, lane(n), lane(w_r), dt, k_r, limit, damping_coeff);
  rotation = vec(r);
  return vec(m);
}

}  // namespace dd::contact
