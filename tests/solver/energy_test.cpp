// Without damping, friction, rolling resistance and cohesion the Hertz contact is conservative: kinetic +
// gravitational + elastic energy of a gas of spheres bouncing in a closed box must stay constant. Velocity Verlet
// at dt = 5 % of the Rayleigh time keeps the error bounded; tolerance 0.5 % of the initial kinetic energy.
#include <catch2/catch.hpp>
#include <cmath>

#include "solver/sim/insertion.hpp"
#include "tests/solver/test_support.hpp"

using namespace dd;

TEST_CASE("energy is conserved without dissipation", "[energy]") {
  test::Material mat{1e7, 0.3, 2000, 1.0};
  const double r = 0.004, half = 0.04;
  auto setup = test::free_space(mat, 0.05 * contact::rayleigh_time(r, 2000, 1e7, 0.3), half + 0.01);
  setup.gravity = Vec3(0, 0, -9.81);
  setup.wall_materials = {test::constants(mat, mat)};
  const Vec3 axes[3] = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()};
  for (int a = 0; a < 3; ++a)
    for (double s : {-1.0, 1.0}) {
      RectWall w;
      w.name = "box";
      w.centre = s * half * axes[a];
      w.u = axes[(a + 1) % 3];
      w.v = axes[(a + 2) % 3];
      w.half_u = w.half_v = half;
      setup.walls.push_back(w);
    }
  SeededStream rng(7);
  Particles p;
  int id = 0;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j)
      for (int k = 0; k < 5; ++k) {
        const Vec3 x(-0.03 + 0.015 * i, -0.03 + 0.015 * j, -0.03 + 0.015 * k);
        const Vec3 v(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
        p.add(id++, x, r * rng.uniform(0.8, 1.0), 2000, v);
      }
  for (int threads : {1, 2}) {
    setup.threads = threads;
    Simulation sim(setup, p);
    auto energy = [&] {
      return sim.kinetic_energy_translational() + sim.kinetic_energy_rotational() + sim.potential_energy() +
             sim.elastic_energy();
    };
    const double e0 = energy(), ke0 = sim.kinetic_energy_translational();
    double worst = 0;
    for (int block = 0; block < 40; ++block) {
      sim.run_steps(500);
      worst = std::max(worst, std::abs(energy() - e0));
    }
    INFO(threads << " threads: largest energy error " << worst << " J of kinetic " << ke0 << " J; rebuilds "
                 << sim.rebuild_count());
    CHECK(worst < 5e-3 * ke0);
    CHECK(sim.rebuild_count() > 5);  // the history and list carry-over were exercised
  }
}
