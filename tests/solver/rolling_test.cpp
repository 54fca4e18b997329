// Rolling resistance: torque limits of CDT, EPSD and EPSD2 (Ai et al. 2011), and a sphere on an incline that
// stops below and rolls above the critical slope tan(alpha_c) = mu_r (moment balance about the contact point:
// m g sin(alpha) R against mu_r R m g cos(alpha)).
#include <catch2/catch.hpp>
#include <cmath>

#include "tests/solver/test_support.hpp"

using namespace dd;

TEST_CASE("CDT torque: constant magnitude mu_r k_n delta R*, against the rolling direction", "[rolling]") {
  const Vec3 w_r(0, 3.0, 0);
  const Vec3 m = contact::rolling_cdt_torque(w_r, 0.3, 2.0, 0.001);
  CHECK(m.norm() == Approx(0.3 * 2.0 * 0.001));
  CHECK(m.normalized().dot(w_r.normalized()) == Approx(-1.0));
  CHECK(contact::rolling_cdt_torque(Vec3::Zero(), 0.3, 2.0, 0.001).norm() == 0.0);
}

TEST_CASE("EPSD/EPSD2 spring: elastic below the limit, capped at mu_r R* |F_n|", "[rolling]") {
  const Vec3 n = Vec3::UnitZ();
  const double k_r = 1e-3, dt = 1e-5, limit = 2e-5;
  const Vec3 w_r(0, 1.0, 0);
  Vec3 stored = Vec3::Zero();
  // Elastic: after k steps the stored torque is -k_r * (k dt w_r).
  for (int k = 0; k < 1000; ++k) contact::rolling_spring_torque(stored, n, w_r, dt, k_r, limit, 0.0, true);
  CHECK(stored.y() == Approx(-k_r * 1000 * dt * 1.0));
  // EPSD damping adds -c w_r below the limit.
  Vec3 s2 = Vec3::Zero();
  const Vec3 t2 = contact::rolling_spring_torque(s2, n, w_r, dt, k_r, 1.0, 0.5, true);
  CHECK(t2.y() == Approx(-k_r * dt - 0.5));
  // Saturation: the limit holds however far it rolls, and the damping is off there.
  for (int k = 0; k < 5000; ++k) contact::rolling_spring_torque(stored, n, w_r, dt, k_r, limit, 0.5, true);
  const Vec3 t = contact::rolling_spring_torque(stored, n, w_r, dt, k_r, limit, 0.5, true);
  CHECK(t.norm() == Approx(limit));
  CHECK(stored.norm() == Approx(limit));
  // Torsion about the normal is removed from the stored torque.
  Vec3 s3(1e-6, 0, 5e-6);
  contact::rolling_spring_torque(s3, n, Vec3::Zero(), dt, k_r, limit, 0.0, true);
  CHECK(s3.z() == 0.0);
  // The default history stores the rotation: the torque is -k_r x rotation with the current stiffness, so rolling
  // back to the start releases it whatever the stiffness did meanwhile (no energy pumped by a varying k_r).
  Vec3 rot = Vec3::Zero();
  const Vec3 tr = contact::rolling_spring_torque_from_rotation(rot, n, w_r, dt, k_r, 1.0, 0.0);
  CHECK(tr.y() == Approx(-k_r * dt));
  contact::rolling_spring_torque_from_rotation(rot, n, w_r, dt, 3 * k_r, 1.0, 0.0);
  const Vec3 back = contact::rolling_spring_torque_from_rotation(rot, n, Vec3(0, -2.0, 0), dt, 0.5 * k_r, 1.0, 0.0);
  CHECK(back.norm() < 1e-18);
  for (int k = 0; k < 10000; ++k) contact::rolling_spring_torque_from_rotation(rot, n, w_r, dt, k_r, limit, 0.5);
  CHECK(contact::rolling_spring_torque_from_rotation(rot, n, w_r, dt, k_r, limit, 0.5).norm() == Approx(limit));
  // Stiffnesses.
  CHECK(contact::epsd_rolling_stiffness(1e4, 0.3, 0.002) == Approx(2.25 * 1e4 * 0.09 * 4e-6));
  CHECK(contact::epsd2_rolling_stiffness(3e4, 0.002) == Approx(3e4 * 4e-6));
}

namespace {

/// Distance rolled in 1 s by a sphere released at rest on a plane tilted by alpha (deg).
double rolled_distance(RollingModel model, double alpha_deg, double mu_r) {
  test::Material mat{1e8, 0.3, 2083, 0.3, 1.0, mu_r, 0.3};
  const double r = 0.005;
  auto setup = test::free_space(mat, 1e-5, 2.0);
  setup.rolling = model;
  setup.walls = {test::floor_plane()};
  setup.wall_materials = {test::constants(mat, mat)};
  const double a = alpha_deg * M_PI / 180;
  setup.gravity = 9.81 * Vec3(std::sin(a), 0, -std::cos(a));
  Particles p;
  p.add(0, Vec3(0, 0, r - 2e-7), r, 2083);
  Simulation sim(setup, p);
  sim.run_steps(100000);
  return sim.particles().x[0].x();
}

}  // namespace

TEST_CASE("sphere on an incline: stops below, rolls above tan(alpha) = mu_r", "[rolling]") {
  const double mu_r = 0.1;  // alpha_c = 5.71 deg
  for (RollingModel m : {RollingModel::kCdt, RollingModel::kEpsd, RollingModel::kEpsd2}) {
    DYNAMIC_SECTION(to_string(m)) {
      const double below = rolled_distance(m, 4.0, mu_r);
      const double above = rolled_distance(m, 8.0, mu_r);
      // Free rolling above the limit: a = g (sin a - mu_r cos a) / 1.4, about 0.28 m/s^2, i.e. 0.14 m in 1 s.
      const double expected = 0.5 * 9.81 * (std::sin(8 * M_PI / 180) - mu_r * std::cos(8 * M_PI / 180)) / 1.4;
      INFO("rolled " << below << " m at 4 deg, " << above << " m at 8 deg (expected about " << expected << " m)");
      CHECK(std::abs(below) < 1e-3);
      CHECK(above == Approx(expected).epsilon(0.05));
    }
  }
  // Without rolling resistance it rolls even at 4 deg.
  CHECK(rolled_distance(RollingModel::kNone, 4.0, mu_r) > 0.1);
}
