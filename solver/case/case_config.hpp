#pragma once
/// The validated content of a case file (docs/case-file.md), SI units.
#include <cstdint>
#include <string>
#include <vector>

#include "solver/geometry/apparatus_geometry.hpp"

namespace dd {

enum class RollingModel { kNone, kCdt, kEpsd, kEpsd2 };
/// A cohesion model, by its position in the registry contact::CohesionModels (contact/cohesion_registry.hpp).
/// The named values are shorthands for the built-in models (the registry checks them); a model added to the
/// registry needs none: its value is contact::model_id<Model>(contact::CohesionModels{}).
enum class CohesionModel : int { kNone, kSjkr, kSjkr2, kLuding, kSjkrConsolidation };
/// Capillary liquid bridges between particles (candidate extension; contact/cohesion_capillary.hpp), by position
/// in contact::BridgeModels, as CohesionModel.
enum class CapillaryModel : int { kNone, kWillett };
/// What the EPSD/EPSD2 rolling spring stores between steps (docs/liggghts.md, "Energy").
enum class RollingHistory {
  kRotation = 0,         ///< the accumulated relative rotation; torque = current k_r x rotation
  /// The torque, incremented by -k_r dt w_r and projected onto the tangent plane each step: LIGGGHTS 3.8's
  /// incremental EPSD2 spring without its missing projection (default; docs/liggghts.md).
  kTorqueProjected = 1,
  kTorqueLiggghts = 2,   ///< the torque, never projected (LIGGGHTS 3.8; injects energy; compatibility only)
};

/// When a separated particle pair forgets its tangential spring (docs/liggghts.md, "What cannot be identical").
enum class PairMemoryClearing {
  kAtSeparation,  ///< at the first step apart (default)
  kAtRebuild,     ///< kept until the next neighbour-list rebuild, as LIGGGHTS 3.8 keeps it (rolling spring: at separation)
};

struct ParticleSpec {
  double density_kg_m3 = 2083.0;
  double youngs_modulus_pa = 1e8;
  double poisson_ratio = 0.3;
  double restitution = 0.2;
  std::string radius_distribution = "uniform";  ///< "uniform" (in radius) or "discrete"
  double radius_min_m = 0.0;
  double radius_max_m = 0.0;
  std::vector<double> radii_m;            ///< discrete classes
  std::vector<double> number_fractions;   ///< discrete classes, sum 1
};

struct ContactSpec {
  double friction_pp = 0.5;             ///< mu_pp
  RollingModel rolling_model = RollingModel::kEpsd2;
  double rolling_friction = 0.3;        ///< mu_r (dimensionless)
  double rolling_viscous_damping = 0.3; ///< eta_r, EPSD only
  CohesionModel cohesion_model = CohesionModel::kSjkr;
  double ced_j_m3 = 0.0;                ///< cohesion energy density, particle-particle
  bool cohesion_reduces_limits = false; ///< LIGGGHTS tangential_reduce: limits use (Hertz+damping - cohesion)
  RollingHistory rolling_history = RollingHistory::kTorqueProjected;  ///< EPSD/EPSD2 spring memory
  PairMemoryClearing pair_memory_clearing = PairMemoryClearing::kAtSeparation;
  bool wall_memory_reset_at_opening = false;  ///< wall springs forgotten when the flaps open (the LIGGGHTS deck's)
  /// Candidate extensions (docs/solver.md "Candidate extensions"); the defaults are the base model.
  double rolling_cohesion_weight = 0.0;  ///< w: rolling limit mu_r R* (F + w F_coh)
  CapillaryModel capillary_model = CapillaryModel::kNone;
  double capillary_surface_tension_n_m = 0.072;  ///< gamma, N/m (water)
  double capillary_contact_angle_deg = 0.0;      ///< theta, degrees
  double capillary_liquid_fraction = 0.01;       ///< phi: bridge volume = phi (V_i + V_j)/2
  /// Luding's elasto-plastic adhesive contact (cohesion_model = "luding"; contact/cohesion_luding.hpp).
  double luding_loading_stiffness_n_m = 1e4;    ///< k1, N/m
  double luding_unloading_stiffness_n_m = 5e4;  ///< k2 >= k1, N/m
  double luding_adhesion_stiffness_n_m = 0.0;   ///< kc, N/m; 0: plastic, no adhesion
  /// kappa of the consolidation-dependent cohesion (cohesion_model = "sjkr_consolidation";
  /// contact/cohesion_consolidation.hpp): F_coh = CED A + kappa F_el,max; 0 = SJKR.
  double consolidation_coefficient = 0.0;
};

/// Material of a wall group; -1 in aed_j_m3 means "same as CED" (the paper's choice).
struct WallMaterial {
  double youngs_modulus_pa = 1e8;
  double poisson_ratio = 0.3;
  double restitution = 0.2;
  double friction = 0.41;
  double rolling_friction = -1.0;  ///< -1: same as contact.rolling_friction
  double aed_j_m3 = -1.0;          ///< -1: same as contact.ced_j_m3
};

struct FillSpec {
  std::int64_t particle_count = 0;      ///< 0: from fill height and packing_fraction
  double packing_fraction = 0.55;       ///< settled solid fraction assumed to size the count
  double settle_ke_per_mass_j_kg = 1e-5;///< settled when (KE_trans+KE_rot)/mass falls below this
  double settle_min_time_s = 0.1;
  double settle_max_time_s = 1.0;
  std::string packing_file;             ///< reuse a saved settled packing instead of filling
  std::string compaction = "none";      ///< "none" | "cohesionless": settle first without cohesion
  double compaction_friction_factor = 0.0;  ///< cohesionless compaction: friction coefficients times this
};

struct TimeSpec {
  double rayleigh_fraction = 0.15;
  double dt_s = 0.0;         ///< 0: from rayleigh_fraction
  double flow_time_s = 1.0;  ///< simulated time after the flaps open
};

/// When a run ends before time.flow_time_s: the discharge has ended (docs/case-file.md, "End of the run").
struct StopSpec {
  bool when_discharged = true;
  /// With when_discharged = false: the run goes on, and the first sample where the criterion holds gets a
  /// snapshot "discharge_ended" (the stopped run's end state) and its times in the run file.
  bool snapshot_when_discharged = false;
  double hold_time_s = 0.3;                ///< the quiet conditions held this long, s
  double ke_per_mass_j_kg = 1e-4;          ///< KE_translational / mass of all particles below this, J/kg
  double mass_rate_fraction_per_s = 0.002; ///< upper box mass lost over the hold time, per s, / initial mass
};

struct OutputSpec {
  double loadcell_interval_s = 0.005;
  std::vector<double> snapshot_times_s;  ///< after opening; the settled state and the end always
  bool vtk = false;
  double checkpoint_interval_s = 0.0;    ///< simulated time; 0 = off
  double arching_mass_fraction = 0.1;    ///< mass loss below this fraction of the fill: "arching"
};

struct GuardSpec {
  double max_overlap_fraction = 0.25;    ///< run-time: overlap / smaller radius
  double implosion_overlap_limit = 0.05; ///< pre-run: SJKR equilibrium overlap / R*
  std::int64_t check_interval_steps = 100;
};

struct CaseConfig {
  std::string source_path;
  std::string resolved_toml;  ///< the case as run (defaults and overrides applied)
  std::vector<std::string> overrides;
  std::uint64_t seed = 1;
  ParticleSpec particles;
  ContactSpec contact;
  WallMaterial walls;            ///< [walls]
  WallMaterial walls_upper_box;  ///< [walls.upper_box] over [walls]: side walls and floor of the upper box
  WallMaterial walls_flaps;      ///< [walls.flaps]
  WallMaterial walls_lower_box;  ///< [walls.lower_box]
  ApparatusGeometry apparatus;
  FillSpec fill;
  TimeSpec time;
  StopSpec stop;
  OutputSpec output;
  GuardSpec guards;

  double wall_aed(const WallMaterial& w) const { return w.aed_j_m3 < 0 ? contact.ced_j_m3 : w.aed_j_m3; }
  double wall_rolling(const WallMaterial& w) const {
    return w.rolling_friction < 0 ? contact.rolling_friction : w.rolling_friction;
  }
};

const char* to_string(RollingModel m);
const char* to_string(CohesionModel m);
const char* to_string(RollingHistory m);
const char* to_string(CapillaryModel m);

}  // namespace dd
