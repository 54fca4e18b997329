#pragma once
/// Capillary liquid bridge between two spheres (wet sand; a candidate extension, docs/solver.md "Candidate
/// extensions"). Pairs only: particles and walls never form a bridge.
///
/// Force (attractive, along the normal), Willett, Adams, Johnson & Seville 2000 (Langmuir 16:9396) closed form:
///   F = 2 pi R_h gamma cos(theta) / (1 + 1.05 S^ + 2.5 S^^2),  S^ = s sqrt(R_h / V)
/// (the same as Willett's 1 + 2.1 S' + 10 S'^2 with the half separation S' = (s/2) sqrt(R_h/V)), with
/// R_h = 2 R1 R2/(R1+R2) (Derjaguin, harmonic mean), s the surface gap (clamped to >= 0 while the spheres
/// overlap, so that in contact the force is the contact value 2 pi R_h gamma cos theta) and V the bridge volume
/// V = phi (V_1 + V_2)/2 (phi: liquid volume per solid volume carried into each bridge).
/// Rupture (Lian, Thornton & Adams 1993): s_rup = (1 + theta/2) V^(1/3), theta in rad.
/// Hysteresis: a bridge forms when the spheres touch and persists while s < s_rup (the flag is the model state, NeighborList::state).
#include <algorithm>
#include <cmath>

#include "solver/case/case_config.hpp"
#include "solver/contact/cohesion_model.hpp"

namespace dd::contact {

/// Constants of the capillary model, computed once at setup. `on` is false for capillary_model = "none" and
/// for a zero surface tension: then the pair loop compiles the base model only.
struct CapillaryConstants {
  bool on = false;
  CapillaryModel model = CapillaryModel::kNone;  ///< kWillett when on (the bridge model the pair loop compiles)
  double surface_tension_n_m = 0.0;  ///< gamma, N/m
  double cos_theta = 1.0;            ///< cos of the contact angle
  double rupture_factor = 1.0;       ///< 1 + theta/2 (theta in rad)
  double liquid_fraction = 0.0;      ///< phi
};

/// Builds the constants; theta in degrees.
inline CapillaryConstants capillary_constants(bool model_on, double gamma_n_m, double contact_angle_deg,
                                              double liquid_fraction) {
  CapillaryConstants c;
  const double theta = contact_angle_deg * M_PI / 180.0;
  c.on = model_on && gamma_n_m > 0.0 && liquid_fraction > 0.0;
  c.model = c.on ? CapillaryModel::kWillett : CapillaryModel::kNone;
  c.surface_tension_n_m = gamma_n_m;
  c.cos_theta = std::cos(theta);
  c.rupture_factor = 1.0 + 0.5 * theta;
  c.liquid_fraction = liquid_fraction;
  return c;
}

/// R_h = 2 R1 R2/(R1+R2), m (= 4 R*).
inline double capillary_harmonic_radius(double r1, double r2) { return 2.0 * r1 * r2 / (r1 + r2); }

/// V = phi (V_1 + V_2)/2 = phi (2/3) pi (R1^3 + R2^3), m^3.
inline double capillary_bridge_volume(double r1, double r2, double phi) {
  return phi * (2.0 / 3.0) * M_PI * (r1 * r1 * r1 + r2 * r2 * r2);
}

/// s_rup = (1 + theta/2) V^(1/3), m.
inline double capillary_rupture_distance(double volume_m3, double rupture_factor) {
  return rupture_factor * std::cbrt(volume_m3);
}

/// Willett force magnitude at surface gap `gap_m` (negative = overlap, clamped to 0), N; attractive.
inline double willett_force(double gap_m, double r_h, double volume_m3, double gamma_n_m, double cos_theta) {
  const double s_hat = std::max(gap_m, 0.0) * std::sqrt(r_h / volume_m3);
  return 2.0 * M_PI * r_h * gamma_n_m * cos_theta / (1.0 + 1.05 * s_hat + 2.5 * s_hat * s_hat);
}

/// Largest rupture distance among pairs of spheres no larger than `r_max`, m (the neighbour-list reach).
inline double capillary_max_rupture_distance(const CapillaryConstants& c, double r_max) {
  if (!c.on) return 0.0;
  return capillary_rupture_distance(capillary_bridge_volume(r_max, r_max, c.liquid_fraction), c.rupture_factor);
}

/// Bridge state update and force of one pair at surface gap `gap_m` (< 0: overlap), N (magnitude, attractive).
/// `bridge`: the stored flag; set on touch, cleared at rupture (then 0 until the next touch).
inline double capillary_pair_force(const CapillaryConstants& c, unsigned char& bridge, double gap_m, double r1,
                                   double r2) {
  if (gap_m < 0.0) {  // touching: the contact value (= willett_force at s = 0, without its sqrt and divisions)
    bridge = 1;
    return 2.0 * M_PI * capillary_harmonic_radius(r1, r2) * c.surface_tension_n_m * c.cos_theta;
  }
  if (!bridge) return 0.0;
  const double v = capillary_bridge_volume(r1, r2, c.liquid_fraction);
  if (gap_m >= 0.0 && gap_m >= capillary_rupture_distance(v, c.rupture_factor)) {
    bridge = 0;
    return 0.0;
  }
  return willett_force(gap_m, capillary_harmonic_radius(r1, r2), v, c.surface_tension_n_m, c.cos_theta);
}

/// No bridges: the base model.
struct NoBridge {
  static constexpr const char* kName = "none";
  static constexpr Reach kReach = Reach::kContact;
  static constexpr bool kState = false;
  static bool on(const CapillaryConstants&) { return false; }
  static double reach_m(const CapillaryConstants&, double) { return 0.0; }
};

/// Willett bridges with Lian's rupture distance (the functions above); the state is the bridge flag (1 from the
/// first touch until rupture). A model of this kind adds its force along the normal after the contact law.
struct WillettBridge {
  static constexpr const char* kName = "willett";
  static constexpr Reach kReach = Reach::kBeyondContact;
  static constexpr bool kState = true;
  static bool on(const CapillaryConstants& c) { return c.on; }
  /// How far beyond R_i + R_j a pair of spheres no larger than r_max may still hold a bridge, m.
  static double reach_m(const CapillaryConstants& c, double r_max) { return capillary_max_rupture_distance(c, r_max); }
  /// Whether a separated pair with this state still feels the model (else its memory is cleared as without it).
  DD_INLINE static bool holds(double state) { return state != 0.0; }
  /// Force magnitude (attractive, N) at surface gap `gap_m` < 0 (touching) or >= 0 (apart); updates the state.
  DD_INLINE static double force(const CapillaryConstants& c, double& state, double gap_m, double r1, double r2) {
    unsigned char bridge = state != 0.0 ? 1 : 0;
    const double f = capillary_pair_force(c, bridge, gap_m, r1, r2);
    state = bridge;
    return f;
  }
};

}  // namespace dd::contact
