#pragma once
/// Consolidation-dependent cohesion (docs/physics.md, "Consolidation-dependent cohesion"): SJKR whose attraction
/// grows linearly with the largest elastic force the contact has carried,
///   F_coh = CED A + kappa F_el,max,   F_el,max = the largest Hertz force k_n delta since the contact formed.
/// The idea is the linear load-dependent adhesion F_H = F_H0 + kappa F_N of Molerus (O. Molerus, "Theory of yield of
/// cohesive powders", Powder Technology 12 (1975) 259-275) and Tomas (J. Tomas, "Adhesion of ultrafine particles - a
/// micromechanical approach", Chemical Engineering Science 62 (2007) 1997-2010): a contact pressed harder flattens
/// and holds more strongly afterwards. Ours is a simplification, not their elastic-plastic contact: the elastic
/// force stays Hertz (no plastic overlap), F_H0 is SJKR's CED A, and the consolidation term is a constant
/// attraction until the spheres separate. kappa = 0 is SJKR exactly, so the model nests the base model.
/// Particle-wall contacts keep plain SJKR with walls.aed_j_m3 (walls keep no model state).
#include "solver/contact/cohesion_model.hpp"
#include "solver/contact/cohesion_sjkr.hpp"

namespace dd::contact {

/// The cohesive force, N, of a contact whose elastic force is `f_el` (N); updates `f_el_max` (N, 0 for a new
/// contact) to the largest elastic force so far. kappa in [0, 0.9] (the case schema checks it).
DD_INLINE double consolidation_cohesion_force(double ced_j_m3, double area_m2, double kappa, double f_el,
                                              double& f_el_max) {
  if (f_el > f_el_max) f_el_max = f_el;  // loading beyond the past maximum: the contact consolidates further
  // With kappa = 0 the sum adds +0 to SJKR's force: the same bits.
  return sjkr_force(ced_j_m3, area_m2) + kappa * f_el_max;
}

/// Energy dissipated by quasi-statically loading an undamped Hertz contact to delta_max and unloading it to
/// separation, J: the SJKR part is conservative; the consolidation term is kappa F_H(delta) while loading and
/// kappa F_max while unloading, so kappa (F_max delta_max - int_0^delta_max F_H) = (3/5) kappa F_max delta_max,
/// with F_H proportional to delta^1.5.
inline double consolidation_cycle_dissipation(double kappa, double f_max, double delta_max) {
  return 0.6 * kappa * f_max * delta_max;
}

/// A loading contact's attraction is CED A + kappa k_n delta, so its static balance with Hertz is SJKR's with the
/// CED divided by 1 - kappa (the implosion pre-check, run/setup.cpp).
inline double consolidation_equivalent_ced(double ced_j_m3, double kappa) { return ced_j_m3 / (1.0 - kappa); }

struct SjkrConsolidationCohesion {
  static constexpr const char* kName = "sjkr_consolidation";
  static constexpr Reach kReach = Reach::kContact;
  static constexpr bool kState = true;  ///< F_el,max, N
  static constexpr bool kBatch = false;  // the batch kernel carries no per-contact state
  static constexpr bool kForce = true;
  using Wall = SjkrCohesion;
  DD_INLINE static double pair_area(double dist, double r_i, double r_j, double, double) {
    return sjkr_pair_area(dist, r_i, r_j);
  }
  DD_INLINE static double wall_area(double d, double r) { return sjkr_wall_area(d, r); }
  DD_INLINE static NormalTerms terms(const PairConstants& pc, double k_n, double delta, double area,
                                     double& f_el_max) {
    const double f_el = k_n * delta;
    return {f_el, consolidation_cohesion_force(pc.ced_j_m3, area, pc.consolidation_coefficient, f_el, f_el_max)};
  }
};

}  // namespace dd::contact
