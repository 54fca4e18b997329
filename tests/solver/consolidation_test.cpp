// Consolidation-dependent cohesion (contact/cohesion_consolidation.hpp; docs/physics.md): the force-overlap loop of
// one contact under loading, unloading and re-loading against the closed form, the attraction at separation, the
// energy dissipated per cycle, kappa = 0 as SJKR bit for bit, the state in the pair loop (kept in contact and
// through rebuilds, forgotten at separation, resumed from a checkpoint), the restitution of a head-on impact, and
// the case key, the implosion pre-check and the refusals (capillary bridges, LIGGGHTS export).
#include <catch2/catch.hpp>

#include <cmath>
#include <sstream>
#include <vector>

#include "solver/case/case_file.hpp"
#include "solver/contact/contact_law.hpp"
#include "solver/core/errors.hpp"
#include "solver/io/liggghts_export.hpp"
#include "solver/run/setup.hpp"
#include "tests/solver/test_support.hpp"

using namespace dd;
using Consolidation = contact::SjkrConsolidationCohesion;

namespace {

constexpr double kR = 0.004;     // both spheres, m (R* = 2 mm)
constexpr double kCed = 1e5;     // J/m3
constexpr double kKappa = 0.3;

/// One undamped, frictionless pair contact of model Coh evaluated at prescribed overlaps (quasi-static).
template <class Coh>
struct Probe {
  contact::PairConstants pc;
  contact::ContactHistory h;
  double state = 0.0;
  explicit Probe(double ced = kCed, double kappa = kKappa) {
    test::Material m;  // restitution 1: no damping; no friction
    m.ced = ced;
    pc = test::constants(m, m);
    pc.consolidation_coefficient = kappa;
  }
  /// Normal force on i along n (positive repulsive), N.
  double at(double delta) {
    contact::ContactGeometry g;
    g.n = Vec3::UnitZ();
    g.delta = delta;
    g.r_eff = 0.5 * kR;
    g.m_eff = 1e-4;
    g.lever_i = g.lever_j = kR - 0.5 * delta;
    g.cohesion_area = Coh::pair_area(2 * kR - delta, kR, kR, delta, g.r_eff);
    const contact::ContactMotion mo{Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
    return contact::evaluate_contact_model<RollingModel::kNone, Coh>(pc, g, mo, h, state, 1e-6, false).force_i.z();
  }
  /// Closed forms: Hertz 4/3 E* sqrt(R*) delta^1.5 and SJKR's CED A (the lens area of the two spheres).
  double hertz(double delta) const { return 4.0 / 3.0 * pc.e_star * std::sqrt(0.5 * kR) * std::pow(delta, 1.5); }
  double sjkr(double delta) const { return pc.ced_j_m3 * contact::sjkr_pair_area(2 * kR - delta, kR, kR); }
};

}  // namespace

TEST_CASE("consolidation cohesion: loading, unloading and re-loading follow the closed form", "[consolidation]") {
  Probe<Consolidation> p;
  const double d_max = 2e-5;
  const int n = 400;
  for (int k = 1; k <= n; ++k) {  // loading: F_coh = CED A + kappa F_H(delta), the state follows F_H
    const double d = d_max * k / n;
    CHECK(p.at(d) == Approx((1 - kKappa) * p.hertz(d) - p.sjkr(d)).epsilon(1e-12));
    CHECK(p.state == Approx(p.hertz(d)).epsilon(1e-12));
  }
  const double f_max = p.state;
  for (int k = n - 1; k >= 1; --k) {  // unloading to near separation: CED A + kappa F_H(delta_max)
    const double d = d_max * k / n;
    CHECK(p.at(d) == Approx(p.hertz(d) - p.sjkr(d) - kKappa * p.hertz(d_max)).epsilon(1e-11).margin(1e-14));
    CHECK(p.state == f_max);
  }
  for (int k = 2; k <= n; ++k) {  // re-loading below delta_max: the same branch
    const double d = d_max * k / n;
    CHECK(p.at(d) == Approx(p.hertz(d) - p.sjkr(d) - kKappa * p.hertz(d_max)).epsilon(1e-11).margin(1e-14));
    CHECK(p.state == f_max);
  }
  for (double d : {1.2 * d_max, 1.5 * d_max}) {  // beyond the old maximum: the state grows again
    CHECK(p.at(d) == Approx((1 - kKappa) * p.hertz(d) - p.sjkr(d)).epsilon(1e-12));
    CHECK(p.state == Approx(p.hertz(d)).epsilon(1e-12));
  }
  CHECK(p.at(d_max) == Approx(p.hertz(d_max) - p.sjkr(d_max) - kKappa * p.hertz(1.5 * d_max)).epsilon(1e-11));
}

TEST_CASE("consolidation cohesion: the attraction at separation is kappa F_H(delta_max)", "[consolidation]") {
  for (double d_max : {5e-6, 2e-5, 8e-5}) {
    // With CED: at delta -> 0+ SJKR's area and Hertz vanish, kappa F_max remains.
    Probe<Consolidation> p;
    p.at(d_max);
    const double tiny = 1e-10 * d_max;
    CHECK(-p.at(tiny) == Approx(kKappa * p.hertz(d_max)).epsilon(1e-6));
    CHECK(p.at(0.0) == Approx(-kKappa * p.hertz(d_max)).epsilon(1e-14));  // the limit itself
    // Without CED the unloading force F_H(delta) - kappa F_max rises with delta: the limit is the largest
    // attraction, the pull-off force, and it grows with the load the contact carried.
    Probe<Consolidation> q(0.0);
    q.at(d_max);
    double f_min = 0.0;
    for (int k = 1000; k >= 1; --k) f_min = std::min(f_min, q.at(d_max * k / 1000));
    // The largest attraction on the grid is at its smallest overlap, d_max/1000.
    CHECK(-f_min == Approx(kKappa * q.hertz(d_max) - q.hertz(d_max / 1000)).epsilon(1e-10));
    CHECK(-f_min < kKappa * q.hertz(d_max));
  }
}

TEST_CASE("consolidation cohesion: a quasi-static cycle dissipates (3/5) kappa F_max delta_max", "[consolidation]") {
  for (double ced : {0.0, kCed}) {
    for (double d_max : {1e-5, 4e-5}) {
      Probe<Consolidation> p(ced);
      const int n = 20000;
      double work_in = 0.0, work_out = 0.0, f_prev = 0.0;
      for (int k = 1; k <= n; ++k) {  // trapezoid sums of F d(delta); the error of delta^1.5 at 0 is O(h^2.5)
        const double f = p.at(d_max * k / n);
        work_in += 0.5 * (f + f_prev) * d_max / n;
        f_prev = f;
      }
      for (int k = n - 1; k >= 0; --k) {  // down to delta = 0, where the force is -kappa F_max
        const double f = p.at(d_max * k / n);
        work_out += 0.5 * (f + f_prev) * d_max / n;
        f_prev = f;
      }
      const double expected = contact::consolidation_cycle_dissipation(kKappa, p.hertz(d_max), d_max);
      CHECK(expected == Approx(0.6 * kKappa * p.hertz(d_max) * d_max));
      INFO("CED " << ced << ", delta_max " << d_max);
      CHECK(work_in - work_out == Approx(expected).epsilon(1e-6));  // the SJKR part cancels
    }
  }
}

TEST_CASE("consolidation cohesion with kappa = 0 is SJKR bit for bit", "[consolidation]") {
  // Damping, friction, EPSD2 rolling, both limit modes, a loading-unloading path with a moving contact.
  test::Material m{1e8, 0.3, 2083, 0.3, 0.5, 0.3, 0.3, 2e5};
  contact::PairConstants pc = test::constants(m, m);
  pc.rolling_cohesion_weight = 0.7;
  for (bool reduce : {false, true}) {
    contact::ContactHistory h_sjkr, h_cons;
    double no_state = 0.0, f_el_max = 0.0;
    for (int k = 0; k < 200; ++k) {
      contact::ContactGeometry g;
      g.n = Vec3(0.3, -0.2, 1.0).normalized();
      g.delta = 3e-5 * std::sin(M_PI * (k + 1) / 201.0);  // loading, then unloading
      g.r_eff = 0.5 * kR;
      g.m_eff = 1e-4;
      g.lever_i = g.lever_j = kR - 0.5 * g.delta;
      g.cohesion_area = contact::sjkr_pair_area(2 * kR - g.delta, kR, kR);
      const contact::ContactMotion mo{Vec3(0.01, 0.02, -0.03 * std::cos(0.1 * k)), Vec3(5, -3, 1), Vec3(-2, 4, 0)};
      const auto a = contact::evaluate_contact_model<RollingModel::kEpsd2, contact::SjkrCohesion>(
          pc, g, mo, h_sjkr, no_state, 1e-6, reduce);
      const auto b = contact::evaluate_contact_model<RollingModel::kEpsd2, Consolidation>(pc, g, mo, h_cons, f_el_max,
                                                                                         1e-6, reduce);
      CHECK(a.force_i == b.force_i);
      CHECK(a.torque_i == b.torque_i);
      CHECK(a.torque_j == b.torque_j);
      CHECK(a.normal_force == b.normal_force);
      CHECK(h_sjkr.shear == h_cons.shear);
      CHECK(h_sjkr.rolling == h_cons.rolling);
    }
    CHECK(f_el_max > 0.0);  // the state is kept even when it has no effect
  }
}

namespace {

std::size_t index_of(const Simulation& sim, std::int64_t id) {
  const auto& p = sim.particles();
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.id[i] == id) return i;
  return p.size();
}

/// Particle 1 at centre distance 2 kR - delta from particle 0 along x.
void move_to(Simulation& sim, double delta) {
  auto& p = sim.particles_mut();
  p.x[index_of(sim, 0)] = Vec3::Zero();
  p.x[index_of(sim, 1)] = Vec3(2 * kR - delta, 0, 0);
  p.v[index_of(sim, 0)] = p.v[index_of(sim, 1)] = Vec3::Zero();
}

/// Force on particle 1 along +x (repulsion positive), and the overlap it was computed at.
double fx1(const Simulation& sim) { return sim.particles().f[index_of(sim, 1)].x(); }
double overlap(const Simulation& sim) {
  const auto& p = sim.particles();
  return 2 * kR - (p.x[index_of(sim, 1)] - p.x[index_of(sim, 0)]).norm();
}

SimulationSetup pair_setup(double dt) {
  test::Material m;  // restitution 1, no friction: the force is a function of the overlap and the state
  m.ced = kCed;
  auto setup = test::free_space(m, dt, 0.1);
  setup.cohesion = CohesionModel::kSjkrConsolidation;
  setup.particle_pair.consolidation_coefficient = kKappa;
  return setup;
}

}  // namespace

TEST_CASE("consolidation state in the pair loop: kept in contact and through rebuilds, forgotten at separation",
          "[consolidation]") {
  const auto setup = pair_setup(1e-6);
  Probe<Consolidation> ref;  // its closed forms, with the same E*
  Particles p;
  p.add(0, Vec3::Zero(), kR, 2500);
  p.add(1, Vec3(2 * kR + 1e-5, 0, 0), kR, 2500);
  Simulation sim(setup, p);
  const double d1 = 2e-5, d2 = 8e-6;
  move_to(sim, d1);
  sim.refresh();  // loading: the state becomes F_H(d1)
  CHECK(fx1(sim) == Approx((1 - kKappa) * ref.hertz(d1) - ref.sjkr(d1)).epsilon(1e-10));
  move_to(sim, d2);
  sim.refresh();  // a rebuild carries the state by particle identity
  CHECK(fx1(sim) == Approx(ref.hertz(d2) - ref.sjkr(d2) - kKappa * ref.hertz(d1)).epsilon(1e-10));
  // Steps without a rebuild (the pair moves ~nm, the skin is 2 mm): the pair loop keeps it.
  const std::int64_t rebuilds = sim.rebuild_count();
  for (int k = 0; k < 5; ++k) {
    sim.step();
    const double d = overlap(sim);
    CHECK(fx1(sim) == Approx(ref.hertz(d) - ref.sjkr(d) - kKappa * ref.hertz(d1)).epsilon(1e-9));
  }
  // Apart by 1 um for one step, then back to d2 with no rebuild in between: the pair loop forgot the state, so d2
  // is a new contact's first loading.
  move_to(sim, -1e-6);
  sim.step();
  CHECK(fx1(sim) == 0.0);
  move_to(sim, d2);
  sim.step();
  const double d = overlap(sim);
  CHECK(fx1(sim) == Approx((1 - kKappa) * ref.hertz(d) - ref.sjkr(d)).epsilon(1e-9));
  CHECK(sim.rebuild_count() == rebuilds);
}

namespace {

/// Two equal spheres in free space approaching head-on at `speed` (m/s each), undamped, without CED.
Simulation head_on(double speed, double kappa) {
  auto setup = pair_setup(2e-7);
  setup.particle_pair.ced_j_m3 = 0.0;
  setup.particle_pair.consolidation_coefficient = kappa;
  Particles p;
  p.add(0, Vec3(-kR - 2e-6, 0, 0), kR, 2500, Vec3(speed, 0, 0));  // a gap of 4 um
  p.add(1, Vec3(kR + 2e-6, 0, 0), kR, 2500, Vec3(-speed, 0, 0));
  return Simulation(setup, p);
}

double speed_of(const Simulation& s, std::int64_t id) { return s.particles().v[index_of(s, id)].x(); }

}  // namespace

TEST_CASE("consolidation pair in the solver: restitution sqrt((1 - 5 kappa/2)/(1 - kappa)), momentum, checkpoint",
          "[consolidation]") {
  // Approach stores (1 - kappa) (2/5) F_max delta_max; the rebound returns (2/5 - kappa) F_max delta_max (Hertz
  // work less kappa F_max over delta_max): e^2 = (1 - 5 kappa/2)/(1 - kappa) at any impact speed, and kappa >= 2/5
  // sticks. The time-step error of the jump at separation is ~ v dt / delta_max ~ 0.3 %.
  for (double kappa : {0.1, 0.3}) {
    for (double v : {0.05, 0.2}) {
      Simulation s = head_on(v, kappa);
      s.run_steps(10000);  // 2 ms: the contact lasts well under 1 ms at these speeds
      REQUIRE((s.particles().x[0] - s.particles().x[1]).norm() > 2 * kR);
      const double e = (speed_of(s, 1) - speed_of(s, 0)) / (2 * v);
      INFO("kappa " << kappa << ", speed " << v);
      CHECK(e == Approx(std::sqrt((1 - 2.5 * kappa) / (1 - kappa))).epsilon(0.01));
      CHECK(speed_of(s, 0) + speed_of(s, 1) == Approx(0.0).margin(1e-12 * v));  // equal masses: momentum zero
    }
  }
  {
    Simulation s = head_on(0.2, 0.5);
    bool apart = false;
    for (int k = 0; k < 50; ++k) {
      s.run_steps(200);
      apart |= (s.particles().x[0] - s.particles().x[1]).norm() >= 2 * kR;
    }
    CHECK_FALSE(apart);
  }
  // The largest force is contact state: a checkpoint taken while the pair unloads resumes bit for bit.
  Simulation a = head_on(0.2, 0.3);
  a.run_steps(1500);  // contact from step 50, deepest at about 1100
  REQUIRE((a.particles().x[0] - a.particles().x[1]).norm() < 2 * kR);
  CHECK(test::resumes_bit_for_bit(a, 3000));
}

TEST_CASE("consolidation case key: its range, the implosion check, no capillary bridges, no LIGGGHTS export",
          "[consolidation]") {
  const std::string small = std::string(DD_SOURCE_DIR) + "/data/cases/small.toml";
  const std::string model = "contact.cohesion_model=sjkr_consolidation";
  const CaseConfig c = load_case(small, {model, "contact.consolidation_coefficient=0.3"});
  CHECK(c.contact.cohesion_model == CohesionModel::kSjkrConsolidation);
  CHECK(particle_pair_constants(c).consolidation_coefficient == 0.3);
  CHECK(wall_pair_constants(c, c.walls).consolidation_coefficient == 0.0);  // walls: plain SJKR
  CHECK(load_case(small, {}).contact.consolidation_coefficient == 0.0);     // the default is SJKR
  for (const char* bad : {"contact.consolidation_coefficient=1.5", "contact.consolidation_coefficient=-0.1"})
    CHECK_THROWS_WITH(load_case(small, {model, bad}),
                      Catch::Contains("contact.consolidation_coefficient") && Catch::Contains("[0, 0.9]"));
  // A loading contact balances Hertz as SJKR at CED / (1 - kappa): CED 3e5 passes at kappa 0.3, not at 0.9.
  CHECK_NOTHROW(check_cohesion_stability(load_case(small, {model, "contact.ced_j_m3=3e5",
                                                           "contact.consolidation_coefficient=0.3"})));
  const CaseConfig hi = load_case(small, {model, "contact.ced_j_m3=3e5", "contact.consolidation_coefficient=0.9"});
  CHECK_THROWS_AS(check_cohesion_stability(hi), PhysicsError);
  CHECK_THROWS_WITH(check_cohesion_stability(hi), Catch::Contains("consolidation_coefficient"));
  CHECK_NOTHROW(check_cohesion_stability(load_case(small, {"contact.ced_j_m3=3e5"})));
  // Both it and capillary bridges keep per-contact state: refused at setup.
  auto setup = pair_setup(1e-6);
  setup.capillary = contact::capillary_constants(true, 0.072, 0.0, 0.01);
  Particles p;
  p.add(0, Vec3::Zero(), kR, 2500);
  CHECK_THROWS_WITH(Simulation(setup, p), Catch::Contains("sjkr_consolidation") && Catch::Contains("willett") &&
                                              Catch::Contains("per-contact state"));
  CHECK_THROWS_WITH(io::liggghts_deck_input(c, io::LiggghtsExportOptions{}),
                    Catch::Contains("sjkr_consolidation") && Catch::Contains("no LIGGGHTS 3.8 equivalent"));
}
