#include "run/setup.hpp"

#include <algorithm>
#include <sstream>

#include "core/errors.hpp"
#include "sim/insertion.hpp"

namespace dd {

TimeStepInfo choose_time_step(const CaseConfig& c) {
  const auto& p = c.particles;
  TimeStepInfo ts;
  ts.rayleigh_time_s = contact::rayleigh_time(min_radius(p), p.density_kg_m3, p.youngs_modulus_pa, p.poisson_ratio);
  ts.dt_s = c.time.dt_s > 0 ? c.time.dt_s : c.time.rayleigh_fraction * ts.rayleigh_time_s;
  ts.rayleigh_fraction = ts.dt_s / ts.rayleigh_time_s;
  return ts;
}

contact::PairConstants particle_pair_constants(const CaseConfig& c) {
  const auto& p = c.particles;
  contact::PairConstants pc;
  pc.e_star = contact::effective_youngs_modulus(p.youngs_modulus_pa, p.poisson_ratio, p.youngs_modulus_pa, p.poisson_ratio);
  pc.g_star = contact::effective_shear_modulus(p.youngs_modulus_pa, p.poisson_ratio, p.youngs_modulus_pa, p.poisson_ratio);
  pc.beta = contact::damping_beta(p.restitution);
  pc.friction = c.contact.friction_pp;
  pc.rolling_friction = c.contact.rolling_friction;
  pc.rolling_damping = c.contact.rolling_viscous_damping;
  pc.ced_j_m3 = c.contact.cohesion_model == CohesionModel::kNone ? 0.0 : c.contact.ced_j_m3;
  pc.rolling_history_mode = static_cast<int>(c.contact.rolling_history);
  pc.rolling_cohesion_weight = c.contact.rolling_cohesion_weight;
  return pc;
}

contact::PairConstants wall_pair_constants(const CaseConfig& c, const WallMaterial& w) {
  const auto& p = c.particles;
  contact::PairConstants pc;
  pc.e_star = contact::effective_youngs_modulus(p.youngs_modulus_pa, p.poisson_ratio, w.youngs_modulus_pa, w.poisson_ratio);
  pc.g_star = contact::effective_shear_modulus(p.youngs_modulus_pa, p.poisson_ratio, w.youngs_modulus_pa, w.poisson_ratio);
  pc.beta = contact::damping_beta(w.restitution);
  pc.friction = w.friction;
  pc.rolling_friction = c.wall_rolling(w);
  pc.rolling_damping = c.contact.rolling_viscous_damping;
  pc.ced_j_m3 = c.contact.cohesion_model == CohesionModel::kNone ? 0.0 : c.wall_aed(w);
  pc.rolling_history_mode = static_cast<int>(c.contact.rolling_history);
  pc.rolling_cohesion_weight = c.contact.rolling_cohesion_weight;
  return pc;
}

contact::CapillaryConstants capillary_constants(const CaseConfig& c) {
  const auto& k = c.contact;
  return contact::capillary_constants(k.capillary_model == CapillaryModel::kWillett, k.capillary_surface_tension_n_m,
                                      k.capillary_contact_angle_deg, k.capillary_liquid_fraction);
}

void check_cohesion_stability(const CaseConfig& c) {
  if (c.contact.cohesion_model == CohesionModel::kNone) return;
  const bool sjkr2 = c.contact.cohesion_model == CohesionModel::kSjkr2;
  const double limit = c.guards.implosion_overlap_limit;
  auto check = [&](const char* what, double ced, double e_star, double youngs) {
    const double ratio = contact::sjkr_equilibrium_overlap_ratio(ced, e_star, sjkr2);
    if (ratio > limit) {
      std::ostringstream os;
      os << "SJKR implosion risk (" << what << "): equilibrium overlap delta/R* = 9 pi^2/4 (CED/E*)^2 = " << ratio
         << " exceeds guards.implosion_overlap_limit = " << limit << " at " << what << " = " << ced
         << " J/m3, E = " << youngs << " Pa (E* = " << e_star << " Pa); raise E or lower the cohesion";
      throw PhysicsError(os.str());
    }
  };
  const auto pp = particle_pair_constants(c);
  check("CED", pp.ced_j_m3, pp.e_star, c.particles.youngs_modulus_pa);
  for (const WallMaterial* w : {&c.walls_upper_box, &c.walls_flaps, &c.walls_lower_box}) {
    const auto pw = wall_pair_constants(c, *w);
    check("AED", pw.ced_j_m3, pw.e_star, w->youngs_modulus_pa);
  }
}

ApparatusWalls apparatus_walls(const CaseConfig& c, double fill_top_z_m) {
  const double r_max = max_radius(c.particles);
  const double wall_height = std::max(c.apparatus.upper_height_m, fill_top_z_m + 2 * r_max);
  return build_apparatus(c.apparatus, wall_height, 0.05 * c.apparatus.lower_width_m + 4 * r_max);
}

SimulationSetup make_setup(const CaseConfig& c, const ApparatusWalls& walls, const TimeStepInfo& ts, int threads) {
  SimulationSetup s;
  s.particle_pair = particle_pair_constants(c);
  s.wall_materials = {wall_pair_constants(c, c.walls_upper_box), wall_pair_constants(c, c.walls_flaps),
                      wall_pair_constants(c, c.walls_lower_box)};
  s.rolling = c.contact.rolling_model;
  s.cohesion = c.contact.cohesion_model;
  s.cohesion_reduces_limits = c.contact.cohesion_reduces_limits;
  s.shear_memory_until_rebuild = c.contact.pair_memory_clearing == PairMemoryClearing::kAtRebuild;
  s.capillary = capillary_constants(c);
  s.gravity = Vec3(0, 0, -9.81);
  s.dt_s = ts.dt_s;
  s.domain = walls.domain;
  s.walls = walls.walls;
  s.threads = threads;
  return s;
}

}  // namespace dd
