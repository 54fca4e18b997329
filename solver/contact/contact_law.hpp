#pragma once
/// One contact evaluated in the fixed order geometry -> normal (Hertz + damping) -> cohesion -> tangential
/// (Coulomb cap) -> rolling. The rolling and cohesion models are template parameters, chosen once at setup.
#include <cmath>

#include "case/case_config.hpp"
#include "contact/cohesion_capillary.hpp"
#include "contact/cohesion_sjkr.hpp"
#include "contact/effective_properties.hpp"
#include "contact/normal_hertz.hpp"
#include "contact/rolling_cdt.hpp"
#include "contact/rolling_epsd.hpp"
#include "contact/rolling_epsd2.hpp"
#include "contact/tangential_history.hpp"

namespace dd::contact {

/// Geometry of one contact, seen from particle i.
struct ContactGeometry {
  Vec3 n;                 ///< unit normal from the partner (j or wall) to i
  double delta = 0.0;     ///< overlap, m (> 0)
  double r_eff = 0.0;     ///< R*, m
  double m_eff = 0.0;     ///< m*, kg
  double lever_i = 0.0;   ///< centre of i to contact plane, m
  double lever_j = 0.0;   ///< centre of j to contact plane, m (0 for a wall)
  double cohesion_area = 0.0;  ///< SJKR area, m^2 (0 without cohesion)
  double rolling_inertia = 0.0;///< I_r, kg m^2 (EPSD damping)
};

/// Relative motion: v_rel = v_i - v_j (centres), angular velocities of i and j (j = 0 for a wall).
struct ContactMotion {
  Vec3 v_rel;
  Vec3 w_i;
  Vec3 w_j;
};

/// History stored with the contact between steps.
struct ContactHistory {
  Vec3 shear = Vec3::Zero();   ///< tangential spring displacement, m
  Vec3 rolling = Vec3::Zero(); ///< EPSD/EPSD2 spring: relative rotation, rad (default) or torque, N m (LIGGGHTS)
  /// The same contact seen from the partner: both vectors change sign.
  ContactHistory flipped() const { return {-shear, -rolling}; }
  /// Some component compares unequal to 0 (the test that decides whether a separated pair's memory is cleared).
  bool nonzero() const {
    return shear.x() != 0.0 || shear.y() != 0.0 || shear.z() != 0.0 || rolling.x() != 0.0 || rolling.y() != 0.0 ||
           rolling.z() != 0.0;
  }
};

/// Unit normal from the vector d between the centres (or from the wall point) and its length dist: one division
/// and three products (the batch kernel forms it the same way, so both round alike).
inline Vec3 unit_normal(const Vec3& d, double dist) { return d * (1.0 / dist); }

struct ContactResult {
  Vec3 force_i;      ///< total force on i, N (j receives -force_i)
  Vec3 torque_i;     ///< N m
  Vec3 torque_j;     ///< N m
  double normal_force = 0.0;  ///< Hertz + damping - cohesion along n, N
};

template <RollingModel Rolling, CohesionModel Cohesion>
DD_INLINE ContactResult evaluate_contact(const PairConstants& pc, const ContactGeometry& g, const ContactMotion& m,
                                      ContactHistory& h, double dt, bool cohesion_reduces_limits) {
  const Vec3& n = g.n;
  const HertzStiffness hz = hertz_stiffness(pc.e_star, g.r_eff, g.m_eff, pc.beta, g.delta);
  const double v_n = m.v_rel.dot(n);
  const double f_hd = hertz_normal_force(hz, g.delta, v_n);
  double f_coh = 0.0;
  if constexpr (Cohesion != CohesionModel::kNone) f_coh = sjkr_force(pc.ced_j_m3, g.cohesion_area);
  const double f_normal = f_hd - f_coh;
  const double f_limit = std::abs(cohesion_reduces_limits ? f_normal : f_hd);

  // Relative velocity of the contact points, tangential part.
  const Vec3 v_c = m.v_rel - (g.lever_i * m.w_i + g.lever_j * m.w_j).cross(n);
  const Vec3 v_t = v_c - v_c.dot(n) * n;
  const double k_t = tangential_stiffness(pc.g_star, g.r_eff, g.delta);
  const double gamma_t = -2.0 * std::sqrt(5.0 / 6.0) * pc.beta * std::sqrt(k_t * g.m_eff);
  const Vec3 f_t = tangential_history_force(h.shear, n, v_t, dt, k_t, gamma_t, pc.friction * f_limit);

  ContactResult r;
  r.normal_force = f_normal;
  r.force_i = f_normal * n + f_t;
  const Vec3 n_x_ft = n.cross(f_t);
  r.torque_i = -g.lever_i * n_x_ft;
  r.torque_j = -g.lever_j * n_x_ft;

  // Rolling limit mu_r R* (F + w F_coh), F = k_n delta (CDT) or f_limit (EPSD/EPSD2), w =
  // contact.rolling_cohesion_weight (candidate extension): w = 0 is the base model exactly (F + 0 = F).
  if constexpr (Rolling != RollingModel::kNone) {
    double f_roll = Rolling == RollingModel::kCdt ? hz.k_n * g.delta : f_limit;
    if constexpr (Cohesion != CohesionModel::kNone) f_roll += pc.rolling_cohesion_weight * f_coh;
    Vec3 w_r = m.w_i - m.w_j;
    w_r -= w_r.dot(n) * n;  // torsion does not roll
    Vec3 m_r;
    if constexpr (Rolling == RollingModel::kCdt) {
      m_r = rolling_cdt_torque(w_r, pc.rolling_friction, f_roll, g.r_eff);
    } else {
      const double limit = pc.rolling_friction * g.r_eff * f_roll;
      double k_r, c_r = 0.0;
      if constexpr (Rolling == RollingModel::kEpsd) {
        k_r = epsd_rolling_stiffness(hz.k_n, pc.rolling_friction, g.r_eff);
        c_r = pc.rolling_damping * 2.0 * std::sqrt(g.rolling_inertia * k_r);
      } else {
        k_r = epsd2_rolling_stiffness(k_t, g.r_eff);
      }
      m_r = pc.rolling_history_mode == 0
                ? rolling_spring_torque_from_rotation(h.rolling, n, w_r, dt, k_r, limit, c_r)
                : rolling_spring_torque(h.rolling, n, w_r, dt, k_r, limit, c_r, pc.rolling_history_mode == 1);
    }
    r.torque_i += m_r;
    r.torque_j -= m_r;
  }
  return r;
}

/// Cohesion area of a particle pair for the chosen model, m^2.
template <CohesionModel Cohesion>
inline double pair_cohesion_area(double dist, double r_i, double r_j, double delta, double r_eff) {
  if constexpr (Cohesion == CohesionModel::kSjkr) return sjkr_pair_area(dist, r_i, r_j);
  else if constexpr (Cohesion == CohesionModel::kSjkr2) return sjkr2_pair_area(delta, r_eff);
  else return 0.0;
}

/// Cohesion area of a particle on a wall (centre distance d < R), m^2.
template <CohesionModel Cohesion>
inline double wall_cohesion_area(double d, double r) {
  if constexpr (Cohesion == CohesionModel::kSjkr) return sjkr_wall_area(d, r);
  else if constexpr (Cohesion == CohesionModel::kSjkr2) return sjkr2_wall_area(d, r);
  else return 0.0;
}

/// Calls f(std::integral_constant<RollingModel,..>, std::integral_constant<CohesionModel,..>) once, so that the
/// per-contact code is compiled for the chosen pair of models.
template <class F>
decltype(auto) dispatch_models(RollingModel r, CohesionModel c, F&& f) {
  auto with_c = [&](auto rc) -> decltype(auto) {
    switch (c) {
      case CohesionModel::kSjkr: return f(rc, std::integral_constant<CohesionModel, CohesionModel::kSjkr>{});
      case CohesionModel::kSjkr2: return f(rc, std::integral_constant<CohesionModel, CohesionModel::kSjkr2>{});
      default: return f(rc, std::integral_constant<CohesionModel, CohesionModel::kNone>{});
    }
  };
  switch (r) {
    case RollingModel::kCdt: return with_c(std::integral_constant<RollingModel, RollingModel::kCdt>{});
    case RollingModel::kEpsd: return with_c(std::integral_constant<RollingModel, RollingModel::kEpsd>{});
    case RollingModel::kEpsd2: return with_c(std::integral_constant<RollingModel, RollingModel::kEpsd2>{});
    default: return with_c(std::integral_constant<RollingModel, RollingModel::kNone>{});
  }
}

}  // namespace dd::contact
