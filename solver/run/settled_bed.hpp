#pragma once
/// A cohesive bed in a box (floor and four side walls), built directly with dd::Simulation, for the
/// settled-bed energy test and the throughput benchmark (bench/bench_solver.cpp).
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "solver/case/case_config.hpp"
#include "solver/run/setup.hpp"
#include "solver/sim/insertion.hpp"
#include "solver/sim/simulation.hpp"

namespace dd::bed {

struct BedSpec {
  int nx = 6, ny = 6;          ///< lattice columns
  std::int64_t count = 300;
  double r_min = 0.0027, r_max = 0.0033;  ///< m (docs/physics.md's LIGGGHTS observation)
  double ced_j_m3 = 7e5;
  RollingModel rolling = RollingModel::kEpsd2;
  RollingHistory history = RollingHistory::kTorqueProjected;  ///< the solver's default
  double dt_s = 1e-5;
  int threads = 1;
  std::uint64_t seed = 7;
  double spacing_factor = 2.1;  ///< lattice spacing / r_max
  bool fcc = false;  ///< square layers stacked ABAB at height spacing/sqrt(2) (12 near neighbours) instead of cubic
};

/// The paper's material (E 1e8, nu 0.3, e 0.2, mu 0.5, mu_r 0.3, rho 2083) with SJKR, walls alike (mu 0.41).
inline CaseConfig bed_case(const BedSpec& b) {
  CaseConfig c;
  c.particles.radius_min_m = b.r_min;
  c.particles.radius_max_m = b.r_max;
  c.contact.rolling_model = b.rolling;
  c.contact.rolling_history = b.history;
  c.contact.ced_j_m3 = b.ced_j_m3;
  c.contact.cohesion_model = b.ced_j_m3 > 0 ? CohesionModel::kSjkr : CohesionModel::kNone;
  c.walls_upper_box = c.walls;
  return c;
}

/// Particles on a jittered lattice (spacing spacing_factor r_max) in a box of nx x ny columns, floor and four side walls.
inline Simulation make_bed(const BedSpec& b) {
  const CaseConfig c = bed_case(b);
  const double s = b.spacing_factor * b.r_max;
  const double wx = b.nx * s, wy = b.ny * s;
  const std::int64_t per_layer = b.fcc ? std::max(1, (b.nx - 1) * (b.ny - 1)) : b.nx * b.ny;
  const double layer_h = b.fcc ? s / std::sqrt(2.0) : s;
  const std::int64_t layers = (b.count + per_layer - 1) / per_layer;
  const double h = (layers + 2) * layer_h + s;
  SimulationSetup st;
  st.particle_pair = particle_pair_constants(c);
  st.wall_materials = {wall_pair_constants(c, c.walls_upper_box)};
  st.rolling = b.rolling;
  st.cohesion = c.contact.cohesion_model;
  st.dt_s = b.dt_s;
  st.threads = b.threads;
  const Vec3 ex = Vec3::UnitX(), ey = Vec3::UnitY(), ez = Vec3::UnitZ();
  st.walls = {make_rect_wall("floor", {0, 0, 0}, ex, wx / 2, ey, wy / 2),
              make_rect_wall("left", {-wx / 2, 0, h / 2}, ey, wy / 2, ez, h / 2),
              make_rect_wall("right", {wx / 2, 0, h / 2}, ey, wy / 2, ez, h / 2),
              make_rect_wall("front", {0, -wy / 2, h / 2}, ex, wx / 2, ez, h / 2),
              make_rect_wall("back", {0, wy / 2, h / 2}, ex, wx / 2, ez, h / 2)};
  st.domain.lo = Vec3(-wx / 2 - s, -wy / 2 - s, -s);
  st.domain.hi = Vec3(wx / 2 + s, wy / 2 + s, h + s);
  SeededStream rng(b.seed);
  Particles p;
  const double jitter = 0.5 * (s - 2 * b.r_max);
  std::int64_t k = 0;
  for (std::int64_t layer = 0; k < b.count; ++layer) {
    const bool odd = b.fcc && layer % 2 == 1;
    const int mx = odd ? b.nx - 1 : b.nx, my = odd ? b.ny - 1 : b.ny;
    const double off = odd ? 1.0 : 0.5;
    for (int iy = 0; iy < my && k < b.count; ++iy) {
      for (int ix = 0; ix < mx && k < b.count; ++ix, ++k) {
        const double r = rng.uniform(b.r_min, b.r_max);
        const double slack = jitter + (b.r_max - r);
        Vec3 x(-wx / 2 + (ix + off) * s, -wy / 2 + (iy + off) * s, s / 2 + static_cast<double>(layer) * layer_h);
        x += Vec3(rng.uniform(-slack, slack), rng.uniform(-slack, slack), rng.uniform(0.0, b.fcc ? 0.0 : slack));
        p.add(k, x, r, c.particles.density_kg_m3);
      }
    }
  }
  return Simulation(st, std::move(p));
}

/// Lets the bed fall and settle: `damped_s` of simulated time with all velocities zeroed every `every` steps
/// (a quick numerical damping), then `free_s` undamped.
inline void settle_bed(Simulation& sim, double damped_s, double free_s, int every = 200) {
  auto& p = sim.particles_mut();
  const auto n_damped = static_cast<std::int64_t>(damped_s / sim.dt_s());
  for (std::int64_t k = 0; k < n_damped; ++k) {
    sim.step();
    if (k % every == every - 1)
      for (std::size_t i = 0; i < p.size(); ++i) p.v[i] = p.w[i] = Vec3::Zero();
  }
  sim.run_steps(static_cast<std::int64_t>(free_s / sim.dt_s()));
}

}  // namespace dd::bed
