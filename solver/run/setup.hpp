#pragma once
/// From a validated case to the integrator's setup: mixing rules, time step, apparatus walls, pre-run checks.
#include "solver/case/case_config.hpp"
#include "solver/geometry/apparatus.hpp"
#include "solver/sim/simulation.hpp"

namespace dd {

struct TimeStepInfo {
  double rayleigh_time_s = 0.0;  ///< of the smallest particle
  double dt_s = 0.0;
  double rayleigh_fraction = 0.0;  ///< dt / t_R actually used
};

TimeStepInfo choose_time_step(const CaseConfig& c);

contact::PairConstants particle_pair_constants(const CaseConfig& c);
contact::PairConstants wall_pair_constants(const CaseConfig& c, const WallMaterial& w);
/// Capillary bridge constants (off unless capillary_model = "willett" with a surface tension > 0).
contact::CapillaryConstants capillary_constants(const CaseConfig& c);

/// Refuses cases whose SJKR equilibrium overlap (Hertz against CED*A) exceeds guards.implosion_overlap_limit,
/// for particle pairs (CED) and particle-wall contacts (AED). Throws PhysicsError naming CED/AED, E and the limit;
/// with cohesion_model = "luding", ConfigError when the time step does not resolve Luding's stiffest spring.
void check_cohesion_stability(const CaseConfig& c);

/// What a case will need, estimated before any work: particles (fill.particle_count or the fill volume at the
/// packing fraction), time steps ((fill.settle_max_time_s + time.flow_time_s) / dt, an upper bound) and memory.
struct ResourceEstimate {
  double particles = 0.0;
  double steps = 0.0;
  double memory_bytes = 0.0;
};
ResourceEstimate estimate_resources(const CaseConfig& c);

/// The limits dem-run checks before it starts (docs/architecture.md, "Reliability"); `dem-run --allow-large`
/// lifts them.
struct ResourceLimits {
  double max_particles = 2e6;
  double max_steps = 2e9;
  double max_memory_bytes = 0.0;  ///< 0: 80 % of this machine's physical memory
};

/// Refuses, with a ConfigError naming the estimate, the limit and --allow-large, a case over `limits`; and, always,
/// one whose guards.check_interval_steps is longer than the whole run (no settling check, and so no opening of
/// the flaps, could ever happen) or whose step count is not a finite number.
void check_resources(const CaseConfig& c, const ResourceLimits& limits, bool enforce_limits = true);

/// Walls of the apparatus with walls tall enough for the loose initial fill (top_z_m).
ApparatusWalls apparatus_walls(const CaseConfig& c, double fill_top_z_m);

/// Everything but the particles: constants, models, walls, domain, dt, threads.
SimulationSetup make_setup(const CaseConfig& c, const ApparatusWalls& walls, const TimeStepInfo& ts, int threads);

}  // namespace dd
