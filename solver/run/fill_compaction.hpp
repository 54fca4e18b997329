#pragma once
/// fill.compaction (docs/case-file.md, "Filling, settling and packing reuse"): how the loose lattice of the fill
/// becomes a bed before the case's own contact laws act. A cohesive fill settled under its own friction and
/// cohesion freezes loose (at the paper's best fit a fill sized for a 300 mm bed stands 455 mm high); the
/// "cohesionless" protocol first settles it without cohesion and with its friction coefficients scaled by
/// fill.compaction_friction_factor (0: frictionless, the densest random packing), and only then switches the
/// case's laws on for the rest before the flaps open.
#include <cstdint>
#include <string>

#include "solver/case/case_config.hpp"
#include "solver/geometry/apparatus.hpp"
#include "solver/run/setup.hpp"
#include "solver/sim/particles.hpp"

namespace dd {

/// The case without cohesion, adhesion and capillary bridges, its sliding and rolling friction coefficients
/// (particles and every wall group) times `friction_factor`; elasticity, damping, density and the time step are
/// the case's own.
CaseConfig compaction_case(const CaseConfig& c, double friction_factor);

struct CompactionResult {
  Particles particles;     ///< the compacted bed, at rest (velocities, spins and wall springs cleared)
  double time_s = 0.0;     ///< simulated compaction time, s (not part of the run's clock)
  std::int64_t steps = 0;
  bool calm = false;       ///< the kinetic-energy criterion held; else it stopped at fill.settle_max_time_s
};

/// Settles `particles` with the flaps closed under compaction_case(c, fill.compaction_friction_factor) until
/// (KE_trans + KE_rot) / mass < fill.settle_ke_per_mass_j_kg after fill.settle_min_time_s, or until
/// fill.settle_max_time_s. Deterministic for a given case, particles and thread count. With `progress`, a line on
/// stderr every few seconds (simulated time and kinetic energy per mass against the criterion).
CompactionResult compact_fill(const CaseConfig& c, const Particles& particles, const ApparatusWalls& walls,
                              const TimeStepInfo& ts, int threads, bool progress = false);

/// Whether fill.compaction asks for a compaction: "none" (or empty) false, "cohesionless" true; ConfigError naming
/// the key otherwise.
bool compaction_requested(const std::string& name);

}  // namespace dd
