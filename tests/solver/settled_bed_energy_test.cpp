/// A settled cohesive bed must not gain rotational energy (docs/liggghts.md, "Energy"): LIGGGHTS 3.8's EPSD2
/// keeps the rolling spring torque unprojected and spins such a bed up; our default projects it, and the
/// alternative memory of the rotation is bounded too.
#include <catch2/catch.hpp>
#include <cmath>

#include "solver/contact/rolling_epsd.hpp"
#include "solver/run/settled_bed.hpp"

using dd::Vec3;

namespace {

struct EnergyEnd {
  double rot_ke_j = 0.0;
  double max_omega = 0.0;
};

EnergyEnd spin_after_settling(dd::RollingHistory history) {
  dd::bed::BedSpec b;  // 300 spheres of 2.7-3.3 mm, CED 7e5, EPSD2 mu_r 0.3, E 1e8, dt 1e-5 s
  b.history = history;
  auto sim = dd::bed::make_bed(b);
  dd::bed::settle_bed(sim, 0.15, 0.6);  // 0.15 s damped fall, then 0.6 s at rest
  EnergyEnd e;
  e.rot_ke_j = sim.kinetic_energy_rotational();
  for (const auto& w : sim.particles().w) e.max_omega = std::max(e.max_omega, w.norm());
  return e;
}

// Bounds: the bed weighs ~0.7 N and rests 30 mm deep; with the projected torque or the rotation history the
// residual spin (free torsion of a few caged particles, which no model here resists) stays at 4e-7 to 7e-7 J and
// 10-23 rad/s. The LIGGGHTS-compatible history reaches ~1e-5 J and > 100 rad/s by then, and grows linearly in omega.
constexpr double kMaxRotKeJ = 2e-6;
constexpr double kMaxOmega = 50.0;  // rad/s

}  // namespace

TEST_CASE("settled cohesive EPSD2 bed keeps its rotational energy bounded with the rotation memory", "[energy][slow]") {
  const EnergyEnd e = spin_after_settling(dd::RollingHistory::kRotation);
  INFO("rotational KE " << e.rot_ke_j << " J, max |omega| " << e.max_omega << " rad/s");
  CHECK(e.rot_ke_j < kMaxRotKeJ);
  CHECK(e.max_omega < kMaxOmega);
}

TEST_CASE("the LIGGGHTS-compatible rolling history fails the same bound (the bound can fail)", "[energy][slow]") {
  const EnergyEnd e = spin_after_settling(dd::RollingHistory::kTorqueLiggghts);
  INFO("rotational KE " << e.rot_ke_j << " J, max |omega| " << e.max_omega << " rad/s");
  CHECK(e.rot_ke_j > kMaxRotKeJ);
  CHECK(e.max_omega > kMaxOmega);
}

TEST_CASE("rotation history: a rotation that returns leaves no torque, whatever k_r did", "[rolling]") {
  const Vec3 n = Vec3::UnitZ();
  const double dt = 1e-5, limit = 1e9;
  Vec3 rot = Vec3::Zero(), torque = Vec3::Zero();
  // Roll forward at a stiff moment and back at a soft one.
  for (int k = 0; k < 100; ++k) {
    dd::contact::rolling_spring_torque_from_rotation(rot, n, Vec3(1, 0, 0), dt, 2.0, limit, 0.0);
    dd::contact::rolling_spring_torque(torque, n, Vec3(1, 0, 0), dt, 2.0, limit, 0.0, true);
  }
  Vec3 m_rot, m_torque;
  for (int k = 0; k < 100; ++k) {
    m_rot = dd::contact::rolling_spring_torque_from_rotation(rot, n, Vec3(-1, 0, 0), dt, 1.0, limit, 0.0);
    m_torque = dd::contact::rolling_spring_torque(torque, n, Vec3(-1, 0, 0), dt, 1.0, limit, 0.0, true);
  }
  CHECK(m_rot.norm() < 1e-12);
  CHECK(m_torque.x() == Approx(-1e-3));  // the torque history keeps -k dt (200 - 100) = -1e-3 N m
}

TEST_CASE("rotation history: plastic cap and tangent-plane projection", "[rolling]") {
  Vec3 rot(0, 0, 0.5);  // torsion left over from a turned normal is dropped
  const Vec3 m = dd::contact::rolling_spring_torque_from_rotation(rot, Vec3::UnitZ(), Vec3(0, 100, 0), 1e-3, 10.0,
                                                                  0.3, 0.0);
  CHECK(m.z() == 0.0);
  CHECK(m.norm() == Approx(0.3));  // -k theta = -1 capped at 0.3
  CHECK(rot.y() == Approx(0.03));  // rotation reset to -M/k_r
  Vec3 t(0, 0, 0.5);
  const Vec3 ml = dd::contact::rolling_spring_torque(t, Vec3::UnitZ(), Vec3::Zero(), 1e-3, 10.0, 1.0, 0.0, false);
  CHECK(ml.z() == Approx(0.5));  // LIGGGHTS keeps the torsion part
}

TEST_CASE("settled cohesive EPSD2 bed keeps its rotational energy bounded with the default projected torque",
          "[energy][slow]") {
  const EnergyEnd e = spin_after_settling(dd::RollingHistory::kTorqueProjected);
  INFO("rotational KE " << e.rot_ke_j << " J, max |omega| " << e.max_omega << " rad/s");
  CHECK(e.rot_ke_j < kMaxRotKeJ);
  CHECK(e.max_omega < kMaxOmega);
}
