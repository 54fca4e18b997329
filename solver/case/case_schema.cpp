#include "solver/case/case_schema.hpp"

#include "solver/contact/cohesion_registry.hpp"

namespace dd {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

KeySpec req(std::string path, KeyKind kind, double min, double max, std::string help, bool min_excl = false) {
  return KeySpec{std::move(path), kind, true, "", min, max, min_excl, {}, std::move(help)};
}
KeySpec opt(std::string path, KeyKind kind, std::string def, double min, double max, std::string help,
            bool min_excl = false) {
  return KeySpec{std::move(path), kind, false, std::move(def), min, max, min_excl, {}, std::move(help)};
}
KeySpec choice(std::string path, bool required, std::string def, std::vector<std::string> choices,
               std::string help) {
  return KeySpec{std::move(path), KeyKind::kString, required, std::move(def), -kInf, kInf, false,
                 std::move(choices), std::move(help)};
}

std::vector<KeySpec> wall_group(const std::string& prefix, bool required) {
  auto key = [&](const char* k) { return prefix + "." + k; };
  if (required) {
    return {req(key("youngs_modulus_pa"), KeyKind::kDouble, 0, kInf, "wall Young's modulus E, Pa", true),
            req(key("poisson_ratio"), KeyKind::kDouble, 0, 0.5, "wall Poisson's ratio nu"),
            req(key("restitution"), KeyKind::kDouble, 0, 1, "particle-wall restitution e", true),
            req(key("friction"), KeyKind::kDouble, 0, 10, "particle-wall sliding friction"),
            opt(key("rolling_friction"), KeyKind::kDouble, "-1.0", -1, 10,
                "particle-wall rolling friction; -1 = contact.rolling_friction"),
            opt(key("aed_j_m3"), KeyKind::kDouble, "-1.0", -1, 1e9,
                "particle-wall adhesion energy density AED, J/m3; -1 = contact.ced_j_m3 (the paper's choice)")};
  }
  // Group tables override single keys of [walls]; absent keys inherit.
  return {opt(key("youngs_modulus_pa"), KeyKind::kDouble, "", 0, kInf, "override of walls.youngs_modulus_pa", true),
          opt(key("poisson_ratio"), KeyKind::kDouble, "", 0, 0.5, "override of walls.poisson_ratio"),
          opt(key("restitution"), KeyKind::kDouble, "", 0, 1, "override of walls.restitution", true),
          opt(key("friction"), KeyKind::kDouble, "", 0, 10, "override of walls.friction"),
          opt(key("rolling_friction"), KeyKind::kDouble, "", -1, 10, "override of walls.rolling_friction"),
          opt(key("aed_j_m3"), KeyKind::kDouble, "", -1, 1e9, "override of walls.aed_j_m3")};
}

std::vector<KeySpec> build() {
  std::vector<KeySpec> s = {
      opt("run.seed", KeyKind::kInt, "1", 0, 9.0e18, "seed of the insertion random stream"),
      opt("run.description", KeyKind::kString, "\"\"", -kInf, kInf, "free text"),

      req("particles.density_kg_m3", KeyKind::kDouble, 1, 1e5, "particle density, kg/m3"),
      req("particles.youngs_modulus_pa", KeyKind::kDouble, 1e3, 1e13, "Young's modulus E, Pa"),
      req("particles.poisson_ratio", KeyKind::kDouble, 0, 0.5, "Poisson's ratio nu"),
      req("particles.restitution", KeyKind::kDouble, 0, 1, "particle-particle restitution e", true),
      choice("particles.radius_distribution", false, "\"uniform\"", {"uniform", "discrete"},
             "uniform in radius between radius_min_m and radius_max_m, or discrete classes"),
      opt("particles.radius_min_m", KeyKind::kDouble, "0.0", 0, 1, "smallest radius, m (uniform)"),
      opt("particles.radius_max_m", KeyKind::kDouble, "0.0", 0, 1, "largest radius, m (uniform)"),
      opt("particles.radii_m", KeyKind::kDoubleList, "[]", 0, 1, "class radii, m (discrete)"),
      opt("particles.number_fractions", KeyKind::kDoubleList, "[]", 0, 1,
          "number fraction of each class (discrete), summing to 1"),

      req("contact.friction_pp", KeyKind::kDouble, 0, 10, "particle-particle sliding friction mu_pp"),
      choice("contact.rolling_model", true, "", {"none", "cdt", "epsd", "epsd2"},
             "rolling resistance (LIGGGHTS rolling_friction cdt/epsd/epsd2)"),
      req("contact.rolling_friction", KeyKind::kDouble, 0, 10, "rolling friction coefficient mu_r"),
      choice("contact.rolling_history", false, "\"torque_projected\"",
             {"torque_projected", "rotation", "torque_liggghts"},
             "EPSD/EPSD2 spring memory: the incremental torque projected onto the tangent plane (LIGGGHTS 3.8's "
             "spring with the projection it lacks), the accumulated rotation (torque from the current stiffness), "
             "or the torque unprojected as LIGGGHTS 3.8 stores it (compatibility only: pumps energy into settled "
             "cohesive beds; docs/liggghts.md)"),
      opt("contact.rolling_viscous_damping", KeyKind::kDouble, "0.3", 0, 1, "EPSD viscous damping ratio eta_r"),
      choice("contact.cohesion_model", true, "", contact::model_names(contact::CohesionModels{}),
             "cohesion (LIGGGHTS cohesion sjkr/sjkr2; luding: Luding's elasto-plastic adhesive contact; "
             "sjkr_consolidation: SJKR plus a consolidation-dependent attraction; docs/physics.md)"),
      req("contact.ced_j_m3", KeyKind::kDouble, 0, 1e9, "cohesion energy density CED, J/m3"),
      opt("contact.cohesion_reduces_limits", KeyKind::kBool, "false", -kInf, kInf,
          "if true the Coulomb and rolling limits use Hertz+damping minus cohesion (LIGGGHTS tangential_reduce on)"),
      choice("contact.pair_memory_clearing", false, "\"separation\"", {"separation", "rebuild"},
             "when a separated pair forgets its tangential spring: at separation, or at the next neighbour-list "
             "rebuild as LIGGGHTS 3.8 does (its rolling spring is cleared at separation in both; docs/liggghts.md)"),
      opt("contact.wall_memory_reset_at_opening", KeyKind::kBool, "false", -kInf, kInf,
          "if true every particle-wall contact forgets its springs when the flaps open, as the exported LIGGGHTS "
          "deck does by replacing its wall fix (docs/liggghts.md)"),
      // Candidate extensions (docs/solver.md "Candidate extensions"): each default is the base model.
      opt("contact.rolling_cohesion_weight", KeyKind::kDouble, "0.0", 0, 5,
          "candidate: w in the rolling torque limit mu_r R* (F + w F_coh), F_coh the SJKR force of the contact "
          "(AED at walls); 0 = base model"),
      choice("contact.capillary_model", false, "\"none\"", contact::model_names(contact::BridgeModels{}),
             "candidate: capillary liquid bridges between particles (Willett et al. 2000 force, Lian et al. 1993 "
             "rupture; no wall bridges); none = base model"),
      opt("contact.capillary_surface_tension_n_m", KeyKind::kDouble, "0.072", 0, 10,
          "candidate: liquid surface tension gamma, N/m (LIGGGHTS surfaceTension; 0.072 = water); 0 = no bridges"),
      opt("contact.capillary_contact_angle_deg", KeyKind::kDouble, "0.0", 0, 90,
          "candidate: liquid-solid contact angle theta, degrees (LIGGGHTS contactAngle)"),
      opt("contact.capillary_liquid_fraction", KeyKind::kDouble, "0.01", 0, 0.2,
          "candidate: bridge liquid volume V = phi (V_i + V_j)/2 as a fraction phi of the particle volumes "
          "(LIGGGHTS' liquid volume per bridge)", true),
      opt("contact.luding_loading_stiffness_n_m", KeyKind::kDouble, "1e4", 0, 1e9,
          "cohesion_model = \"luding\": loading stiffness k1 of the particle pairs' normal spring, N/m", true),
      opt("contact.luding_unloading_stiffness_n_m", KeyKind::kDouble, "5e4", 0, 1e9,
          "cohesion_model = \"luding\": unloading and re-loading stiffness k2, N/m; at least k1 (k1 = k2: elastic)",
          true),
      opt("contact.luding_adhesion_stiffness_n_m", KeyKind::kDouble, "0.0", 0, 1e9,
          "cohesion_model = \"luding\": adhesion stiffness kc, N/m: pull-off force kc (k2-k1)/(k2+kc) delta_max; 0 "
          "= plastic without adhesion"),
      opt("contact.consolidation_coefficient", KeyKind::kDouble, "0.0", 0, 0.9,
          "cohesion_model = \"sjkr_consolidation\": kappa in the pairs' cohesive force CED A + kappa F_el,max, "
          "F_el,max the largest Hertz force the contact has carried; 0 = SJKR"),
  };
  for (auto& k : wall_group("walls", true)) s.push_back(k);
  for (const char* g : {"walls.upper_box", "walls.flaps", "walls.lower_box"})
    for (auto& k : wall_group(g, false)) s.push_back(k);
  std::vector<KeySpec> rest = {
      req("apparatus.upper_width_m", KeyKind::kDouble, 0.01, 10, "inner width of the upper box, m", false),
      req("apparatus.upper_depth_m", KeyKind::kDouble, 0.005, 10, "inner depth of the upper box, m"),
      req("apparatus.upper_height_m", KeyKind::kDouble, 0.01, 10, "wall height of the upper box, m"),
      req("apparatus.fill_height_m", KeyKind::kDouble, 0.005, 10, "fill height of the settled bed, m"),
      req("apparatus.slot_width_m", KeyKind::kDouble, 0.001, 10, "slot width in the upper floor, m"),
      req("apparatus.lower_width_m", KeyKind::kDouble, 0.01, 20, "inner width of the lower box, m"),
      req("apparatus.lower_depth_m", KeyKind::kDouble, 0.005, 10, "inner depth of the lower box, m"),
      req("apparatus.lower_drop_m", KeyKind::kDouble, 0.01, 20, "lower floor below the upper floor, m"),

      opt("fill.particle_count", KeyKind::kInt, "0", 0, 5e7, "number of particles; 0 = from fill height"),
      opt("fill.packing_fraction", KeyKind::kDouble, "0.55", 0.2, 0.74, "settled solid fraction used to size the count"),
      opt("fill.settle_ke_per_mass_j_kg", KeyKind::kDouble, "1e-5", 0, 1e3,
          "settled when kinetic energy per mass falls below this, J/kg; 0: never, the flaps open at settle_max_time_s"),
      opt("fill.settle_min_time_s", KeyKind::kDouble, "0.1", 0, 100, "shortest settling time, s"),
      opt("fill.settle_max_time_s", KeyKind::kDouble, "1.0", 0, 1000,
          "longest settling time, s; the flaps open then even if not settled (recorded)", true),
      opt("fill.packing_file", KeyKind::kString, "\"\"", -kInf, kInf,
          "settled packing saved by --save-packing, reused instead of filling (docs/case-file.md)"),
      choice("fill.compaction", false, "\"none\"", {"none", "cohesionless"},
             "none: the fill settles under the case's own laws; cohesionless: it settles first without cohesion and "
             "adhesion, its friction coefficients times fill.compaction_friction_factor, then rests under the case's "
             "laws (docs/case-file.md)"),
      opt("fill.compaction_friction_factor", KeyKind::kDouble, "0", 0, 1,
          "cohesionless compaction: sliding and rolling friction (particles and walls) times this; 0: frictionless, "
          "the densest bed; 1: the case's friction"),

      opt("time.rayleigh_fraction", KeyKind::kDouble, "0.15", 0, 1, "time step as a fraction of the Rayleigh time", true),
      opt("time.dt_s", KeyKind::kDouble, "0.0", 0, 1, "explicit time step, s; 0 = from rayleigh_fraction"),
      req("time.flow_time_s", KeyKind::kDouble, 0, 1000,
          "simulated time after the flaps open, s: the longest a run flows (see stop.when_discharged)"),

      opt("stop.when_discharged", KeyKind::kBool, "true", -kInf, kInf,
          "end the run before time.flow_time_s once the discharge has ended (docs/case-file.md, \"End of the run\")"),
      opt("stop.snapshot_when_discharged", KeyKind::kBool, "false", -kInf, kInf,
          "with stop.when_discharged = false: snapshot \"discharge_ended\" where the run would have stopped, and go on"),
      opt("stop.hold_time_s", KeyKind::kDouble, "0.3", 0, 100,
          "the discharge has ended when the quiet conditions below held for this long, s", true),
      opt("stop.ke_per_mass_j_kg", KeyKind::kDouble, "1e-4", 0, 1000,
          "quiet: translational kinetic energy per mass of all particles below this, J/kg", true),
      opt("stop.mass_rate_fraction_per_s", KeyKind::kDouble, "0.002", 0, 1,
          "quiet: the upper box loses less than this fraction of its initial mass per second over the hold time",
          true),

      opt("output.loadcell_interval_s", KeyKind::kDouble, "0.005", 0, 100, "load-cell sample interval, s", true),
      opt("output.snapshot_times_s", KeyKind::kDoubleList, "[]", 0, 1000,
          "snapshot times after opening, s (settled and end always written)"),
      opt("output.vtk", KeyKind::kBool, "false", -kInf, kInf, "also write VTK (.vtp) snapshots for ParaView"),
      opt("output.checkpoint_interval_s", KeyKind::kDouble, "0.0", 0, 1000,
          "checkpoint every this much simulated time, s; 0 = off"),
      opt("output.arching_mass_fraction", KeyKind::kDouble, "0.1", 0, 1,
          "mass loss below this fraction of the fill counts as arching"),

      opt("guards.max_overlap_fraction", KeyKind::kDouble, "0.25", 0, 1,
          "stop if any overlap exceeds this fraction of the smaller radius", true),
      opt("guards.implosion_overlap_limit", KeyKind::kDouble, "0.05", 0, 1,
          "refuse a case whose SJKR equilibrium overlap / R* exceeds this", true),
      opt("guards.check_interval_steps", KeyKind::kInt, "100", 1, 1e9, "steps between run-time checks"),
  };
  for (auto& k : rest) s.push_back(k);
  return s;
}

}  // namespace

const std::vector<KeySpec>& case_schema() {
  static const std::vector<KeySpec> schema = build();
  return schema;
}

}  // namespace dd
