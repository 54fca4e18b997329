// Oblique elastic impact of a sphere on a rigid plane (Chung & Ooi 2011 test 4): Al oxide sphere R = 2.5 mm,
// 3.9 m/s, mu = 0.092. Gross sliding throughout the contact sets in at tan(theta) = (7/2) mu (1 + e)
// (Maw, Barber & Fawcett 1976); beyond it the rebound spin is w = 5/2 mu (1+e) v_n / R.
#include <catch2/catch.hpp>
#include <cmath>

#include "tests/solver/test_support.hpp"

using namespace dd;

namespace {

constexpr double kRadius = 0.0025, kSpeed = 3.9, kMu = 0.092, kE = 1.0;

struct Rebound {
  double spin_ratio;  ///< rebound spin / gross-sliding value 5/2 mu (1+e) v_n / R
  double slip_m_s;    ///< tangential velocity of the contact point at separation, v_x - w R
};

/// Rebound of an impact at an incidence angle (deg, from the normal).
Rebound rebound(double theta_deg) {
  test::Material sphere{380e9, 0.23, 4000, kE, kMu};
  test::Material rigid{1e30, 0.0, 1.0};
  auto setup = test::free_space(sphere, 1.0, 0.5);
  setup.wall_materials = {test::constants(sphere, rigid)};
  setup.walls = {test::floor_plane()};
  const double th = theta_deg * M_PI / 180;
  const double vn = kSpeed * std::cos(th), vt = kSpeed * std::sin(th);
  const double m = 4000 * 4.0 / 3.0 * M_PI * std::pow(kRadius, 3);
  const double tc = 2.868 * std::pow(m * m / (kRadius * std::pow(setup.wall_materials[0].e_star, 2) * vn), 0.2);
  setup.dt_s = tc / 2000;
  Particles p;
  p.add(0, Vec3(0, 0, kRadius + 1e-9), kRadius, 4000, Vec3(vt, 0, -vn));
  Simulation sim(setup, p);
  sim.run_steps(3000);
  REQUIRE(sim.particles().x[0].z() > kRadius);  // separated
  const double w = sim.particles().w[0].y();
  return {w * kRadius / (2.5 * kMu * (1 + kE) * vn), sim.particles().v[0].x() - w * kRadius};
}

double spin_ratio(double theta_deg) { return rebound(theta_deg).spin_ratio; }

}  // namespace

TEST_CASE("oblique impact: spin in the gross-sliding regime", "[tangential]") {
  for (double theta : {40.0, 50.0, 60.0, 70.0, 80.0}) {
    INFO("incidence " << theta << " deg");
    CHECK(spin_ratio(theta) == Approx(1.0).epsilon(0.01));
  }
}

TEST_CASE("oblique impact: sliding-to-rolling transition angle", "[tangential]") {
  const double theta_c = std::atan(3.5 * kMu * (1 + kE)) * 180 / M_PI;  // 32.8 deg
  // Below the transition the contact sticks for part of the impact and the spin stays below the sliding value.
  for (double theta : {10.0, 20.0}) {
    INFO("incidence " << theta << " deg");
    CHECK(spin_ratio(theta) < 0.97);
  }
  // Gross sliding through the whole impact leaves the contact point still sliding forwards at separation;
  // below the transition it sticks and the Mindlin spring reverses the slip. Find the sign change by bisection.
  double lo = 20, hi = 45;
  REQUIRE(rebound(lo).slip_m_s < 0);
  REQUIRE(rebound(hi).slip_m_s > 0);
  while (hi - lo > 0.05) {
    const double mid = 0.5 * (lo + hi);
    (rebound(mid).slip_m_s < 0 ? lo : hi) = mid;
  }
  INFO("transition at " << lo << " deg, theory " << theta_c << " deg");
  CHECK(std::abs(lo - theta_c) <= 0.5);
}
