#include "solver/run/fill_compaction.hpp"

#include <chrono>
#include <cstdio>

#include "solver/core/errors.hpp"
#include "solver/sim/simulation.hpp"

namespace dd {

namespace {
void scale_wall(WallMaterial& w, double rolling_pp, double k) {
  w.friction *= k;
  w.rolling_friction = (w.rolling_friction < 0 ? rolling_pp : w.rolling_friction) * k;
  w.aed_j_m3 = 0.0;
}
}  // namespace

CaseConfig compaction_case(const CaseConfig& c, double friction_factor) {
  CaseConfig f = c;
  const double rolling_pp = c.contact.rolling_friction;
  for (WallMaterial* w : {&f.walls, &f.walls_upper_box, &f.walls_flaps, &f.walls_lower_box})
    scale_wall(*w, rolling_pp, friction_factor);
  f.contact.friction_pp *= friction_factor;
  f.contact.rolling_friction *= friction_factor;
  if (friction_factor == 0.0) f.contact.rolling_model = RollingModel::kNone;
  f.contact.cohesion_model = CohesionModel::kNone;
  f.contact.ced_j_m3 = 0.0;
  f.contact.rolling_cohesion_weight = 0.0;
  f.contact.capillary_model = CapillaryModel::kNone;
  return f;
}

bool compaction_requested(const std::string& name) {
  if (name == "cohesionless") return true;
  if (name == "none" || name.empty()) return false;
  throw ConfigError("fill.compaction = \"" + name + "\" is not one of \"none\", \"cohesionless\"");
}

CompactionResult compact_fill(const CaseConfig& c, const Particles& particles, const ApparatusWalls& walls,
                              const TimeStepInfo& ts, int threads, bool progress) {
  const CaseConfig loose = compaction_case(c, c.fill.compaction_friction_factor);
  Simulation sim(make_setup(loose, walls, ts, threads), particles);
  const std::int64_t check = c.guards.check_interval_steps;
  CompactionResult out;
  auto last_line = std::chrono::steady_clock::now();
  for (;;) {
    sim.run_steps(check, c.guards.max_overlap_fraction);
    if (sim.overlap_step() >= 0)
      throw PhysicsError("fill.compaction: overlap / radius " + std::to_string(sim.overlap_fraction()) + " at t = " +
                         std::to_string(sim.overlap_time_s()) + " s exceeds guards.max_overlap_fraction");
    sim.check_finite();
    const double t = sim.time_s();
    const double ke = (sim.kinetic_energy_translational() + sim.kinetic_energy_rotational()) / sim.total_mass();
    out.calm = ke < c.fill.settle_ke_per_mass_j_kg && t >= c.fill.settle_min_time_s;
    if (out.calm || t >= c.fill.settle_max_time_s) break;
    if (progress && std::chrono::steady_clock::now() - last_line > std::chrono::seconds(5)) {
      last_line = std::chrono::steady_clock::now();
      std::fprintf(stderr, "\rdem-run: compacting | t %.3f s of at most %.3f | KE/mass %.2e J/kg (settled below %.2e)  ",
                   t, c.fill.settle_max_time_s, ke, c.fill.settle_ke_per_mass_j_kg);
    }
  }
  if (progress) std::fprintf(stderr, "\n");
  out.time_s = sim.time_s();
  out.steps = sim.step_count();
  // A new bed from the positions: at rest, with no wall springs from the compaction.
  const Particles& p = sim.particles();
  for (std::size_t i = 0; i < p.size(); ++i) out.particles.add(p.id[i], p.x[i], p.radius[i], c.particles.density_kg_m3);
  return out;
}

}  // namespace dd
