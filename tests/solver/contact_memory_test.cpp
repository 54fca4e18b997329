// When a separated pair forgets its springs (contact.pair_memory_clearing, SimulationSetup::
// shear_memory_until_rebuild) and the neighbour-list rebuild that ends a kept spring (docs/liggghts.md, "What
// cannot be identical"): at separation by default; LIGGGHTS 3.8 keeps the tangential spring until its next
// rebuild and copies only touching pairs' history there.
#include <catch2/catch.hpp>
#include <cmath>

#include "solver/sim/neighbor_list.hpp"
#include "tests/solver/test_support.hpp"

using namespace dd;

namespace {

constexpr double kR = 0.003;  // m

/// Two spheres touching with a small overlap; the upper one slides along x (builds a tangential spring) and
/// drifts apart along z slowly enough to stay listed for many steps after it separates.
Simulation sliding_pair(bool keep_until_rebuild, double skin_m = 0.0) {
  test::Material m;
  m.friction = 0.5;
  m.restitution = 0.5;
  SimulationSetup s = test::free_space(m, 1e-6, 0.1);
  s.rolling = RollingModel::kEpsd2;
  s.particle_pair.rolling_friction = 0.3;
  s.shear_memory_until_rebuild = keep_until_rebuild;
  s.skin_m = skin_m;
  Particles p;
  p.add(0, Vec3(0, 0, 0), kR, 2000);
  p.add(1, Vec3(0, 0, 2 * kR - 2e-6), kR, 2000, Vec3(0.05, 0, 0.01));
  return Simulation(s, p);
}

double gap(const Simulation& sim) { return (sim.particles().x[0] - sim.particles().x[1]).norm() - 2 * kR; }

}  // namespace

TEST_CASE("pair memory: forgotten at separation by default, kept until the next rebuild when asked",
          "[contact_memory]") {
  for (bool keep : {false, true}) {
    CAPTURE(keep);
    Simulation sim = sliding_pair(keep);
    sim.step();
    REQUIRE(gap(sim) < 0);
    REQUIRE(sim.pairs_with_memory() == 1);  // touching and sliding: a tangential spring
    const auto rebuilds = sim.rebuild_count();
    int steps = 0;
    while (gap(sim) < 0 && steps < 100000) { sim.step(); ++steps; }
    REQUIRE(gap(sim) > 0);
    sim.step();  // the first step apart is where the memory is cleared
    REQUIRE(sim.rebuild_count() == rebuilds);  // still the same list
    CHECK(sim.pairs_with_memory() == (keep ? 1 : 0));
    // Drift on until a rebuild: a kept spring of a pair that does not touch ends there.
    steps = 0;
    while (sim.rebuild_count() == rebuilds && steps < 2000000) { sim.step(); ++steps; }
    REQUIRE(sim.rebuild_count() > rebuilds);
    REQUIRE(gap(sim) > 0);
    CHECK(sim.pairs_with_memory() == 0);
  }
}

/// The sliding pair separates, stays apart for a few steps, is turned back and touches again; returns the tangential
/// (x) velocity of the upper sphere 200 steps after it touches again.
double velocity_after_recontact(bool keep_until_rebuild, double skin_m) {
  Simulation sim = sliding_pair(keep_until_rebuild, skin_m);
  sim.step();
  REQUIRE(gap(sim) < 0);
  int steps = 0;
  while (gap(sim) < 0 && steps < 100000) { sim.step(); ++steps; }
  REQUIRE(gap(sim) > 0);
  for (int k = 0; k < 20; ++k) sim.step();
  Particles& p = sim.particles_mut();
  p.v[1].z() = p.v[0].z() - 0.01;  // back towards the lower sphere
  steps = 0;
  while (gap(sim) > 0 && steps < 100000) { sim.step(); ++steps; }
  REQUIRE(gap(sim) < 0);
  for (int k = 0; k < 200; ++k) sim.step();
  return sim.particles().v[1].x();
}

TEST_CASE("memory kept until the rebuild makes a re-contact depend on the Verlet skin (a numerical setting)",
          "[contact_memory]") {
  // Why clearing at separation is the default, though LIGGGHTS 3.8 keeps a separated pair's tangential spring until
  // its next rebuild (docs/liggghts.md, "Agreement in the cohesive regime"): with that rule a pair that touches again
  // before the next rebuild takes up its old spring, one that touches again after it starts afresh, so the contact
  // force depends on when the rebuild falls, i.e. on the skin. A skin of 1e-7 m rebuilds every step or two here (the
  // pair slides at 0.05 m/s, dt 1e-6 s), one of 1e-3 m not once in the whole episode.
  const double small_skin = 1e-7, large_skin = 1e-3;
  const double sep_small = velocity_after_recontact(false, small_skin);
  const double sep_large = velocity_after_recontact(false, large_skin);
  const double keep_small = velocity_after_recontact(true, small_skin);
  const double keep_large = velocity_after_recontact(true, large_skin);
  CAPTURE(sep_small, sep_large, keep_small, keep_large);
  // Clearing at separation: the same motion whatever the skin (only the pair-list bookkeeping differs).
  CHECK(std::abs(sep_small - sep_large) <= 1e-9 * std::abs(sep_large));
  // Kept until the rebuild: the small skin forgets the spring, as clearing at separation does; the large skin does not.
  CHECK(std::abs(keep_small - sep_small) <= 1e-9 * std::abs(sep_small));
  CHECK(std::abs(keep_large - keep_small) > 1e-3 * std::abs(keep_small));
}

TEST_CASE("neighbour-list rebuild: drop_apart_history keeps only touching pairs' history", "[contact_memory]") {
  // Three spheres in a row: 0-1 touching, 1-2 apart but within the skin.
  const DomainBox box{Vec3::Constant(-0.1), Vec3::Constant(0.1)};
  for (bool drop : {false, true}) {
    CAPTURE(drop);
    Particles p;
    p.add(0, Vec3(0, 0, 0), kR, 2000);
    p.add(1, Vec3(2 * kR - 1e-5, 0, 0), kR, 2000);
    p.add(2, Vec3(4 * kR + 5e-4, 0, 0), kR, 2000);
    NeighborList nl;
    rebuild_neighbor_list(p, nl, 2 * kR + 0.002, box, 0.002, 1);
    REQUIRE(nl.neighbors.size() == 2);  // 0-1 and 1-2 (0-2 is beyond the cutoff)
    for (auto& h : nl.history) h.shear = Vec3(1e-6, 0, 0);
    rebuild_neighbor_list(p, nl, 2 * kR + 0.002, box, 0.002, 1, false, nullptr, drop);
    REQUIRE(nl.neighbors.size() == 2);
    int kept = 0;
    for (const auto& h : nl.history) kept += h.nonzero() ? 1 : 0;
    CHECK(kept == (drop ? 1 : 2));
  }
}

TEST_CASE("wall memory: clear_wall_memory forgets the tangential spring of a wall contact", "[contact_memory]") {
  // A sphere resting on a floor with friction and rolling resistance, started sliding slowly enough to stick: the
  // wall spring stretches until the sphere stops (v_x = 0, the spring at its largest). There one copy forgets it.
  test::Material m;
  m.friction = 0.5;
  m.restitution = 0.5;
  auto make = [&]() {
    SimulationSetup s = test::free_space(m, 1e-6, 0.1);
    s.gravity = Vec3(0, 0, -9.81);
    s.walls = {test::floor_plane()};
    // Rolling resistance at the wall, so that the sphere sticks instead of rolling on.
    s.rolling = RollingModel::kEpsd2;
    s.wall_materials[0].rolling_friction = 1.0;
    Particles p;
    p.add(0, Vec3(0, 0, kR - 2e-7), kR, 2000, Vec3(0.002, 0, 0));
    return Simulation(s, p);
  };
  Simulation kept = make(), cleared = make();
  int steps = 0;
  while (kept.particles().v[0].x() > 0 && steps < 200000) {
    kept.step();
    cleared.step();
    ++steps;
  }
  REQUIRE(steps < 200000);
  const double spring_force = std::abs(kept.wall_forces()[0].x());
  REQUIRE(spring_force > 1e-6);
  cleared.clear_wall_memory();
  kept.step();
  cleared.step();
  CHECK(std::abs(kept.wall_forces()[0].x()) > 0.9 * spring_force);
  // What remains is what one step rebuilds: the damping and k_t v_t dt of the contact point's slip (about 11 %).
  CHECK(std::abs(cleared.wall_forces()[0].x()) < 0.25 * spring_force);
}
