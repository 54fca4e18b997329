#pragma once
/// Elasto-plastic adhesive contact of Luding (S. Luding, "Cohesive, frictional powders: contact models for tension",
/// Granular Matter 10 (2008) 235-246), the hysteretic spring of Walton & Braun with an adhesive branch, with a
/// constant unloading stiffness k2 (docs/physics.md, "Luding's elasto-plastic adhesive contact"):
///   loading (delta = delta_max, the largest overlap so far):  f = k1 delta
///   unloading and re-loading:                                 f = k2 (delta - delta_0),  delta_0 = (1 - k1/k2) delta_max
///   adhesive limit:                                           f >= -kc delta
/// The unloading branch meets the adhesive limit at delta_min = (k2 - k1)/(k2 + kc) delta_max, so the pull-off
/// force kc delta_min grows with the largest past overlap. On the adhesive branch delta_max follows the overlap,
/// delta_max = (k2 + kc)/(k2 - k1) delta, so that re-loading from there takes the k2 branch through the current
/// point. The spring replaces the Hertz elastic force of particle pairs; the damping, the tangential spring and the
/// rolling resistance are those of the base model. Particle-wall contacts keep SJKR adhesion with walls.aed_j_m3.
#include "solver/contact/cohesion_model.hpp"
#include "solver/contact/cohesion_sjkr.hpp"

namespace dd::contact {

/// The normal spring force (positive: repulsive), N, at overlap `delta` > 0; updates `delta_max` (m, 0 for a new
/// contact). k1 <= k2, kc >= 0 (N/m; the case schema checks them).
DD_INLINE double luding_force(double k1, double k2, double kc, double delta, double& delta_max) {
  if (delta > delta_max) delta_max = delta;  // on the loading branch
  const double delta_0 = (1.0 - k1 / k2) * delta_max;
  const double f_unload = k2 * (delta - delta_0);
  const double f_load = k1 * delta;
  const double f_adhesive = -kc * delta;
  if (f_unload >= f_load) return f_load;
  if (f_unload > f_adhesive) return f_unload;
  delta_max = (k2 + kc) / (k2 - k1) * delta;  // k2 > k1 here: with k2 = k1 the unloading branch is the loading one
  return f_adhesive;
}

/// The largest attractive force of a contact loaded to `delta_max`, N: kc delta_min.
inline double luding_pull_off_force(double k1, double k2, double kc, double delta_max) {
  return kc * (k2 - k1) / (k2 + kc) * delta_max;
}

/// Energy dissipated by loading to delta_max and unloading to separation, J: the loading work k1 delta_max^2 / 2
/// less the work returned, (k1 delta_max)^2 / (2 k2) - (kc delta_min)^2 / (2 k2) - kc delta_min^2 / 2.
inline double luding_cycle_dissipation(double k1, double k2, double kc, double delta_max) {
  const double d_min = (k2 - k1) / (k2 + kc) * delta_max;
  const double returned = (k1 * delta_max) * (k1 * delta_max) / (2.0 * k2) - (kc * d_min) * (kc * d_min) / (2.0 * k2) -
                          0.5 * kc * d_min * d_min;
  return 0.5 * k1 * delta_max * delta_max - returned;
}

struct LudingCohesion {
  static constexpr const char* kName = "luding";
  static constexpr Reach kReach = Reach::kContact;
  static constexpr bool kState = true;  ///< delta_max, m
  static constexpr bool kBatch = false;
  static constexpr bool kForce = true;
  using Wall = SjkrCohesion;
  DD_INLINE static double pair_area(double, double, double, double, double) { return 0.0; }
  DD_INLINE static double wall_area(double d, double r) { return sjkr_wall_area(d, r); }
  DD_INLINE static NormalTerms terms(const PairConstants& pc, double, double delta, double, double& delta_max) {
    const double f = luding_force(pc.luding_k1_n_m, pc.luding_k2_n_m, pc.luding_kc_n_m, delta, delta_max);
    return {f > 0.0 ? f : 0.0, f < 0.0 ? -f : 0.0};
  }
};

}  // namespace dd::contact
