#pragma once
/// Small builders shared by the solver tests: free space, one material, optional walls.
#include <cstdint>
#include <sstream>

#include "solver/contact/effective_properties.hpp"
#include "solver/sim/simulation.hpp"

namespace dd::test {

struct Material {
  double youngs_pa = 1e8;
  double poisson = 0.3;
  double density = 2500.0;
  double restitution = 1.0;
  double friction = 0.0;
  double rolling_friction = 0.0;
  double rolling_damping = 0.0;
  double ced = 0.0;
};

inline contact::PairConstants constants(const Material& a, const Material& b) {
  contact::PairConstants pc;
  pc.e_star = contact::effective_youngs_modulus(a.youngs_pa, a.poisson, b.youngs_pa, b.poisson);
  pc.g_star = contact::effective_shear_modulus(a.youngs_pa, a.poisson, b.youngs_pa, b.poisson);
  pc.beta = contact::damping_beta(a.restitution);
  pc.friction = a.friction;
  pc.rolling_friction = a.rolling_friction;
  pc.rolling_damping = a.rolling_damping;
  pc.ced_j_m3 = a.ced;
  return pc;
}

/// A setup in a cubic domain of half-width `half_box_m` without gravity or walls.
inline SimulationSetup free_space(const Material& m, double dt, double half_box_m = 1.0) {
  SimulationSetup s;
  s.particle_pair = constants(m, m);
  s.wall_materials = {s.particle_pair};
  s.gravity = Vec3::Zero();
  s.dt_s = dt;
  s.domain.lo = Vec3::Constant(-half_box_m);
  s.domain.hi = Vec3::Constant(half_box_m);
  s.threads = 1;
  return s;
}

/// An infinite plane through the origin with normal +z (walls are two-sided).
inline RectWall floor_plane() {
  RectWall w;
  w.name = "floor";
  w.u = Vec3::UnitX();
  w.v = Vec3::UnitY();
  return w;
}

/// Whether a simulation restored from a checkpoint of `a` taken now follows `a` bit for bit (every particle's
/// position and velocity) over the next `steps` steps; runs both.
inline bool resumes_bit_for_bit(Simulation& a, std::int64_t steps) {
  std::stringstream ckpt;
  a.save_state(ckpt);
  Simulation b = Simulation::from_state(a.setup(), ckpt);
  a.run_steps(steps);
  b.run_steps(steps);
  for (std::size_t i = 0; i < a.particles().x.size(); ++i)
    if (!(a.particles().x[i] == b.particles().x[i]) || !(a.particles().v[i] == b.particles().v[i])) return false;
  return true;
}

}  // namespace dd::test
