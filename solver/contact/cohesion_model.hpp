#pragma once
/// The interface of a cohesion sub-model (docs/architecture.md, "Contact sub-models"). A model is a struct of
/// static members, listed in cohesion_registry.hpp and chosen once at setup; the pair loop is compiled for it, so
/// no model is looked up per contact. Two kinds, each with its own registry and case key:
///
/// Contact cohesion (contact.cohesion_model; part of the normal force, so of the Coulomb and rolling limits):
///   kName           its case-file name (its CohesionModel value is its position in the registry)
///   kReach          Reach::kContact (the pair loop evaluates it only while the spheres overlap)
///   kState          whether it keeps one double per particle pair (NeighborList::state; 0 for a new contact,
///                   reset to 0 at separation, carried over rebuilds and saved in checkpoints)
///   kBatch          whether the batch kernel (contact_batch.hpp) covers it
///   Wall            the contact-cohesion model that particle-wall contacts use (walls keep no model state)
///   pair_area(dist, r_i, r_j, delta, r_eff), wall_area(d, r): the cohesion area of a contact, m^2
///   terms(pc, k_n, delta, area, state): the elastic and the cohesive part of the normal force, N
///
/// Bridges (contact.capillary_model; added to the contact force, outside the limits):
///   kName, kReach   Reach::kBeyondContact: a bridge may act across a gap, so the neighbour list reaches as far
///   kState          as above (the bridge flag)
///   on(c), reach_m(c, r_max), touching_force(c, state, gap, r_i, r_j), apart_force(...): see WillettBridge
#include "solver/case/case_config.hpp"
#include "solver/contact/effective_properties.hpp"
#include "solver/core/vec.hpp"

namespace dd::contact {

enum class Reach { kContact, kBeyondContact };

/// The normal force of a touching contact before damping: F_n = elastic - gamma_n v_n - cohesion (N; positive
/// elastic pushes apart, positive cohesion pulls together).
struct NormalTerms {
  double elastic;
  double cohesion;
};

/// Hertz alone.
struct NoCohesion {
  static constexpr const char* kName = "none";
  static constexpr Reach kReach = Reach::kContact;
  static constexpr bool kState = false;
  static constexpr bool kBatch = true;
  static constexpr bool kForce = false;  ///< no cohesive force at all (the kernel then skips its terms)
  using Wall = NoCohesion;
  DD_INLINE static double pair_area(double, double, double, double, double) { return 0.0; }
  DD_INLINE static double wall_area(double, double) { return 0.0; }
  DD_INLINE static NormalTerms terms(const PairConstants&, double k_n, double delta, double, double&) {
    return {k_n * delta, 0.0};
  }
};

}  // namespace dd::contact
