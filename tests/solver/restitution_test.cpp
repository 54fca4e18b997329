// Restitution of the Hertz + damping law for e = 0.2, 0.5, 0.9. The LIGGGHTS damping
// gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*) makes the normal restitution of a Hertz contact independent of speed and
// equal to the input e (checked by a separate RK4 integration of m x'' = -K x^1.5 - C x^0.25 x', which gives e to
// 1e-7, provided the damped force may turn attractive near separation, as here). Tolerance 0.5 %: the solver's
// velocity-Verlet step is t_c/2000 and contact end is detected to within one step.
#include <catch2/catch.hpp>
#include <cmath>

#include "tests/solver/test_support.hpp"

using namespace dd;

namespace {

/// Independent reference: RK4 on the scalar overlap ODE, returns -v_out/v_in.
double reference_restitution(double e, double e_star, double r_eff, double m_eff, double v0) {
  const double beta = contact::damping_beta(e);
  const double k = 4.0 / 3.0 * e_star * std::sqrt(r_eff);                                   // F = k x^1.5
  const double c = -2.0 * std::sqrt(5.0 / 6.0) * beta * std::sqrt(2.0 * e_star * std::sqrt(r_eff) * m_eff);  // x^0.25
  const double tc = 2.868 * std::pow(m_eff * m_eff / (r_eff * e_star * e_star * v0), 0.2);
  const double h = tc / 20000;
  double x = 0, v = v0;
  auto acc = [&](double xx, double vv) {
    const double p = std::max(xx, 0.0);
    return -(k * std::pow(p, 1.5) + c * std::pow(p, 0.25) * vv) / m_eff;
  };
  for (int i = 0; i < 10'000'000; ++i) {
    const double k1x = v, k1v = acc(x, v);
    const double k2x = v + 0.5 * h * k1v, k2v = acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
    const double k3x = v + 0.5 * h * k2v, k3v = acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
    const double k4x = v + h * k3v, k4v = acc(x + h * k3x, v + h * k3v);
    x += h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
    v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (x < 0) return -v / v0;
  }
  return -1;
}

}  // namespace

TEST_CASE("normal restitution of particle-particle and particle-wall impacts", "[restitution]") {
  for (double e : {0.2, 0.5, 0.9}) {
    for (double v0 : {0.5, 2.0}) {
      DYNAMIC_SECTION("e = " << e << ", v = " << v0 << " m/s") {
        test::Material mat{1e8, 0.3, 2083, e};
        const double r = 0.003;
        const double m = 2083 * 4.0 / 3.0 * M_PI * r * r * r;
        const auto pc = test::constants(mat, mat);
        const double tc = 2.868 * std::pow(std::pow(m / 2, 2) / (r / 2 * pc.e_star * pc.e_star * 2 * v0), 0.2);
        CHECK(reference_restitution(e, pc.e_star, r / 2, m / 2, 2 * v0) == Approx(e).epsilon(1e-4));

        // Pair, head-on at +-v0.
        Particles p;
        p.add(0, Vec3(-r - 1e-9, 0, 0), r, 2083, Vec3(v0, 0, 0));
        p.add(1, Vec3(r + 1e-9, 0, 0), r, 2083, Vec3(-v0, 0, 0));
        Simulation pair(test::free_space(mat, tc / 2000, 0.1), p);
        pair.run_steps(4000);
        const double e_pair = (pair.particles().v[1] - pair.particles().v[0]).x() / (2 * v0);
        INFO("pair restitution " << e_pair);
        CHECK(std::abs(e_pair - e) < 0.005 * e);

        // Wall at rest, same material.
        auto setup = test::free_space(mat, tc / 2000, 0.1);
        setup.walls = {test::floor_plane()};
        Particles q;
        q.add(0, Vec3(0, 0, r + 1e-9), r, 2083, Vec3(0, 0, -v0));
        Simulation wall(setup, q);
        wall.run_steps(4000);
        const double e_wall = wall.particles().v[0].z() / v0;
        INFO("wall restitution " << e_wall);
        CHECK(std::abs(e_wall - e) < 0.005 * e);
      }
    }
  }
}
