#include "solver/run/setup.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "solver/contact/cohesion_consolidation.hpp"
#include "solver/core/errors.hpp"
#include "solver/sim/insertion.hpp"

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
  pc.rolling_history = c.contact.rolling_history;
  pc.rolling_cohesion_weight = c.contact.rolling_cohesion_weight;
  pc.luding_k1_n_m = c.contact.luding_loading_stiffness_n_m;
  pc.luding_k2_n_m = c.contact.luding_unloading_stiffness_n_m;
  pc.luding_kc_n_m = c.contact.luding_adhesion_stiffness_n_m;
  pc.consolidation_coefficient = c.contact.consolidation_coefficient;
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
  pc.rolling_history = c.contact.rolling_history;
  pc.rolling_cohesion_weight = c.contact.rolling_cohesion_weight;
  return pc;
}

contact::CapillaryConstants capillary_constants(const CaseConfig& c) {
  const auto& k = c.contact;
  return contact::capillary_constants(k.capillary_model == CapillaryModel::kWillett, k.capillary_surface_tension_n_m,
                                      k.capillary_contact_angle_deg, k.capillary_liquid_fraction);
}

/// Luding's springs are linear: the time step must resolve the stiffest branch (k2 or kc) of the lightest pair,
/// whose half period is pi sqrt(m*/k); 1/10 of it, as the Rayleigh fraction does for Hertz.
void check_luding_time_step(const CaseConfig& c) {
  const auto& k = c.contact;
  const double stiffness = std::max(k.luding_unloading_stiffness_n_m, k.luding_adhesion_stiffness_n_m);
  const double r = min_radius(c.particles);
  const double m_eff = 0.5 * c.particles.density_kg_m3 * 4.0 / 3.0 * M_PI * r * r * r;
  const double limit = 0.1 * M_PI * std::sqrt(m_eff / stiffness);
  const double dt = choose_time_step(c).dt_s;
  if (dt > limit) {
    std::ostringstream os;
    os << "contact.cohesion_model = \"luding\": the time step " << dt << " s exceeds 1/10 of the half period "
       << "pi sqrt(m*/k) of the stiffest spring (k = " << stiffness << " N/m, contact.luding_unloading_stiffness_n_m "
       << "or contact.luding_adhesion_stiffness_n_m, m* = " << m_eff << " kg of the smallest pair): use time.dt_s <= "
       << limit << " s or softer springs";
    throw ConfigError(os.str());
  }
}

void check_cohesion_stability(const CaseConfig& c) {
  if (c.contact.cohesion_model == CohesionModel::kNone) return;
  if (c.contact.cohesion_model == CohesionModel::kLuding) check_luding_time_step(c);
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
  // Luding's pairs have no SJKR force (their walls do: AED). A loading consolidation contact pulls with
  // CED A + kappa k_n delta: SJKR's balance at CED / (1 - kappa).
  if (c.contact.cohesion_model == CohesionModel::kSjkrConsolidation)
    check("CED/(1 - contact.consolidation_coefficient)",
          contact::consolidation_equivalent_ced(pp.ced_j_m3, pp.consolidation_coefficient), pp.e_star,
          c.particles.youngs_modulus_pa);
  else if (c.contact.cohesion_model != CohesionModel::kLuding)
    check("CED", pp.ced_j_m3, pp.e_star, c.particles.youngs_modulus_pa);
  for (const WallMaterial* w : {&c.walls_upper_box, &c.walls_flaps, &c.walls_lower_box}) {
    const auto pw = wall_pair_constants(c, *w);
    check("AED", pw.ced_j_m3, pw.e_star, w->youngs_modulus_pa);
  }
}

ResourceEstimate estimate_resources(const CaseConfig& c) {
  ResourceEstimate e;
  const auto& a = c.apparatus;
  // As particle_count_for_fill, in floating point: a radius of 1e-7 m must give a huge number, not an overflow.
  e.particles = c.fill.particle_count > 0
                    ? static_cast<double>(c.fill.particle_count)
                    : c.fill.packing_fraction * a.upper_width_m * a.upper_depth_m * a.fill_height_m /
                          mean_particle_volume(c.particles);
  const double dt = choose_time_step(c).dt_s;
  e.steps = (c.fill.settle_max_time_s + c.time.flow_time_s) / dt;
  // Per particle: the state and its reordering copy (~0.8 kB), the neighbour list and its spare (~1.1 kB), the
  // wall contacts; then ~0.2 kB per stored snapshot (in the run and again in the run file's image).
  const double snapshots = static_cast<double>(c.output.snapshot_times_s.size()) + 2.0;
  e.memory_bytes = e.particles * (2500.0 + 200.0 * snapshots);
  return e;
}

void check_resources(const CaseConfig& c, const ResourceLimits& limits, bool enforce_limits) {
  const ResourceEstimate e = estimate_resources(c);
  const double dt = choose_time_step(c).dt_s;
  std::ostringstream os;
  if (!std::isfinite(e.steps) || !(dt > 0) || !std::isfinite(e.particles)) {
    os << "the run cannot be estimated (time step " << dt << " s, " << e.particles << " particles): check time.dt_s "
       << "and the particle sizes";
    throw ConfigError(os.str());
  }
  const double interval_s = static_cast<double>(c.guards.check_interval_steps) * dt;
  if (interval_s > c.fill.settle_max_time_s + c.time.flow_time_s) {
    os << "guards.check_interval_steps = " << c.guards.check_interval_steps << " steps of " << dt << " s is "
       << interval_s << " s, longer than the whole run (" << c.fill.settle_max_time_s + c.time.flow_time_s
       << " s): the settling check, and so the opening of the flaps, would never happen; use at most "
       << std::max<double>(1.0, std::floor((c.fill.settle_max_time_s + c.time.flow_time_s) / dt)) << " steps";
    throw ConfigError(os.str());
  }
  if (!enforce_limits) return;
  double mem_limit = limits.max_memory_bytes;
  if (!(mem_limit > 0)) {
    const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
    mem_limit = pages > 0 && page > 0 ? 0.8 * static_cast<double>(pages) * static_cast<double>(page) : 1e300;
  }
  os.precision(3);
  if (e.particles > limits.max_particles) {
    os << "about " << e.particles << " particles (fill volume / particle volume at fill.packing_fraction) exceed the "
       << "limit of " << limits.max_particles << " for one run here; check the radii and the apparatus, or pass "
       << "--allow-large (a cluster run)";
    throw ConfigError(os.str());
  }
  if (e.memory_bytes > mem_limit) {
    os << "the run needs about " << e.memory_bytes / 1e9 << " GB of memory (" << e.particles << " particles), more "
       << "than the " << mem_limit / 1e9 << " GB allowed here (80 % of this machine's memory); pass --allow-large "
       << "to run anyway";
    throw ConfigError(os.str());
  }
  if (e.steps > limits.max_steps) {
    os << "about " << e.steps << " time steps of " << dt << " s ((fill.settle_max_time_s + time.flow_time_s) / dt) "
       << "exceed the limit of " << limits.max_steps << "; check time.dt_s, or pass --allow-large";
    throw ConfigError(os.str());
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
