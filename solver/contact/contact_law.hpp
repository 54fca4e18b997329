#pragma once
/// One contact evaluated in the fixed order geometry -> normal (Hertz + damping) -> cohesion -> tangential
/// (Coulomb cap) -> rolling. contact_kernel is the one source of that sequence: the scalar law (evaluate_contact)
/// and every lane of the batch kernel (contact_batch.cpp) call it. The rolling model is a template parameter and the
/// cohesion model a type of cohesion_registry.hpp, both chosen once at setup.
#include <cmath>
#include <tuple>
#include <type_traits>

#include "solver/case/case_config.hpp"
#include "solver/contact/cohesion_registry.hpp"
#include "solver/contact/effective_properties.hpp"
#include "solver/contact/lane_vec.hpp"
#include "solver/contact/normal_hertz.hpp"
#include "solver/contact/rolling_cdt.hpp"
#include "solver/contact/rolling_epsd.hpp"
#include "solver/contact/rolling_epsd2.hpp"
#include "solver/contact/tangential_history.hpp"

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
DD_INLINE L3 unit_normal(const L3& d, double dist) { return d * (1.0 / dist); }

struct ContactResult {
  Vec3 force_i;      ///< total force on i, N (j receives -force_i)
  Vec3 torque_i;     ///< N m
  Vec3 torque_j;     ///< N m
  double normal_force = 0.0;  ///< Hertz + damping - cohesion along n, N
};

/// The geometry, motion, history and result of contact_kernel as plain doubles (one lane of the batch kernel).
struct LaneContact {
  L3 n;
  double delta, r_eff, m_eff, lever_i, lever_j, cohesion_area, rolling_inertia;
  L3 v_rel, w_i, w_j;
};
struct LaneHistory {
  L3 shear, rolling;
  double state;  ///< the cohesion model's per-contact state (cohesion_model.hpp kState)
};
struct LaneResult {
  L3 force_i, torque_i, torque_j;
  double normal_force;
};

/// The contact law of one contact (docs/physics.md): updates the history `h`, returns the forces and torques.
/// `reduce`: the Coulomb and rolling limits use the normal force with cohesion (contact.cohesion_reduces_limits).
/// Branch-free where the batch kernel uses it; a choice between two results is a select of both.
template <RollingModel Rolling, class Cohesion>
DD_INLINE LaneResult contact_kernel(const PairConstants& pc, const LaneContact& g, LaneHistory& h, double dt,
                                    bool reduce) {
  const L3& n = g.n;
  const HertzStiffness hz = hertz_stiffness(pc.e_star, g.r_eff, g.m_eff, pc.beta, g.delta);
  const double v_n = dot(g.v_rel, n);
  const NormalTerms nt = Cohesion::terms(pc, hz.k_n, g.delta, g.cohesion_area, h.state);
  const double f_hd = nt.elastic - hz.gamma_n * v_n;
  double f_coh = 0.0;
  if constexpr (Cohesion::kForce) f_coh = nt.cohesion;
  const double f_normal = f_hd - f_coh;
  const double f_limit = std::fabs(reduce ? f_normal : f_hd);

  // Relative velocity of the contact points, tangential part.
  const L3 v_c = g.v_rel - cross(g.lever_i * g.w_i + g.lever_j * g.w_j, n);
  const L3 v_t = tangential_part(v_c, n);
  const double k_t = tangential_stiffness_from_root(pc.g_star, hz.root);
  const double gamma_t = tangential_damping(pc.beta, k_t, g.m_eff);
  const L3 f_t = tangential_history_force(h.shear, n, v_t, dt, k_t, gamma_t, pc.friction * f_limit);

  LaneResult r;
  r.normal_force = f_normal;
  r.force_i = f_normal * n + f_t;
  const L3 n_x_ft = cross(n, f_t);
  r.torque_i = -g.lever_i * n_x_ft;
  r.torque_j = -g.lever_j * n_x_ft;

  // Rolling limit mu_r R* (F + w F_coh), F = the elastic normal force (CDT; k_n delta under Hertz, the cohesion
  // model's own under a model that replaces Hertz, e.g. Luding's) or f_limit (EPSD/EPSD2), w =
  // contact.rolling_cohesion_weight (candidate extension): w = 0 is the base model exactly (F + 0 = F).
  if constexpr (Rolling != RollingModel::kNone) {
    double f_roll = Rolling == RollingModel::kCdt ? nt.elastic : f_limit;
    if constexpr (Cohesion::kForce) f_roll += pc.rolling_cohesion_weight * f_coh;
    const L3 w_r = tangential_part(g.w_i - g.w_j, n);  // torsion does not roll
    L3 m_r;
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
      m_r = pc.rolling_history == RollingHistory::kRotation
                ? rolling_spring_torque_from_rotation(h.rolling, n, w_r, dt, k_r, limit, c_r)
                : rolling_spring_torque(h.rolling, n, w_r, dt, k_r, limit, c_r,
                                        pc.rolling_history == RollingHistory::kTorqueProjected);
    }
    r.torque_i = r.torque_i + m_r;
    r.torque_j = r.torque_j - m_r;
  }
  return r;
}

/// The contact law on Eigen vectors (the scalar paths of the solver). `state`: the cohesion model's per-contact
/// state (unused by models without one).
template <RollingModel Rolling, class Cohesion>
DD_INLINE ContactResult evaluate_contact_model(const PairConstants& pc, const ContactGeometry& g,
                                               const ContactMotion& m, ContactHistory& h, double& state, double dt,
                                               bool cohesion_reduces_limits) {
  const LaneContact lc{lane(g.n),      g.delta,         g.r_eff,         g.m_eff,   g.lever_i,
                       g.lever_j,      g.cohesion_area, g.rolling_inertia, lane(m.v_rel), lane(m.w_i),
                       lane(m.w_j)};
  LaneHistory lh{lane(h.shear), lane(h.rolling), state};
  const LaneResult r = contact_kernel<Rolling, Cohesion>(pc, lc, lh, dt, cohesion_reduces_limits);
  h.shear = vec(lh.shear);
  if constexpr (Rolling == RollingModel::kEpsd || Rolling == RollingModel::kEpsd2) h.rolling = vec(lh.rolling);
  state = lh.state;
  return {vec(r.force_i), vec(r.torque_i), vec(r.torque_j), r.normal_force};
}

/// The model type of a CohesionModel value (for callers that hold the enum, such as the tests).
template <CohesionModel C>
struct CohesionOf {
  template <class... M>
  static auto pick(ModelList<CohesionModel, M...>) {
    return std::tuple_element_t<static_cast<std::size_t>(C), std::tuple<M...>>{};
  }
  using type = decltype(pick(CohesionModels{}));
};
template <CohesionModel C>
using cohesion_t = typename CohesionOf<C>::type;

template <RollingModel Rolling, CohesionModel Cohesion>
DD_INLINE ContactResult evaluate_contact(const PairConstants& pc, const ContactGeometry& g, const ContactMotion& m,
                                         ContactHistory& h, double dt, bool cohesion_reduces_limits) {
  double state = 0.0;
  return evaluate_contact_model<Rolling, cohesion_t<Cohesion>>(pc, g, m, h, state, dt, cohesion_reduces_limits);
}

/// Cohesion area of a particle pair for the chosen model, m^2.
template <CohesionModel Cohesion>
inline double pair_cohesion_area(double dist, double r_i, double r_j, double delta, double r_eff) {
  return cohesion_t<Cohesion>::pair_area(dist, r_i, r_j, delta, r_eff);
}

/// Cohesion area of a particle on a wall (centre distance d < R), m^2.
template <CohesionModel Cohesion>
inline double wall_cohesion_area(double d, double r) {
  return cohesion_t<Cohesion>::Wall::wall_area(d, r);
}

/// Calls f(std::integral_constant<RollingModel,..>, Cohesion{}, Bridge{}) once, with the model types of the
/// registries, so that the per-contact code is compiled for the chosen models. An enum value without a registry
/// entry is a ConfigError.
template <class F>
void dispatch_models(RollingModel r, CohesionModel c, CapillaryModel b, F&& f) {
  auto with_models = [&](auto rc) {
    visit_model("contact.cohesion_model", c, [&](auto cm) {
      visit_model("contact.capillary_model", b, [&](auto bm) { f(rc, cm, bm); }, BridgeModels{});
    }, CohesionModels{});
  };
  switch (r) {
    case RollingModel::kNone: return with_models(std::integral_constant<RollingModel, RollingModel::kNone>{});
    case RollingModel::kCdt: return with_models(std::integral_constant<RollingModel, RollingModel::kCdt>{});
    case RollingModel::kEpsd: return with_models(std::integral_constant<RollingModel, RollingModel::kEpsd>{});
    case RollingModel::kEpsd2: return with_models(std::integral_constant<RollingModel, RollingModel::kEpsd2>{});
  }
  throw ConfigError("contact.rolling_model: value " + std::to_string(static_cast<int>(r)) + " is not a known model");
}

}  // namespace dd::contact
