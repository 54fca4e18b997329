// Normal elastic impacts against Hertz theory: the Chung & Ooi (2011) benchmark tests 1-3
// (values in docs/physics.md). Tolerance 1 %: the time step is t_c/4000, so step discretisation
// contributes well under 0.1 %.
#include <catch2/catch.hpp>
#include <cmath>

#include "tests/solver/test_support.hpp"

using namespace dd;

namespace {

struct ImpactMeasure {
  double delta_max = 0, force_max = 0, contact_time = 0;
};

struct Analytic {
  double delta_max, force_max, contact_time;
};

Analytic hertz_theory(double m_eff, double r_eff, double e_star, double v) {
  const double d = std::pow(15.0 * m_eff * v * v / (16.0 * e_star * std::sqrt(r_eff)), 0.4);
  return {d, 4.0 / 3.0 * e_star * std::sqrt(r_eff) * std::pow(d, 1.5),
          2.868 * std::pow(m_eff * m_eff / (r_eff * e_star * e_star * v), 0.2)};
}

/// Runs the impact until separation and records overlap, force and contact duration.
template <class OverlapFn, class ForceFn>
ImpactMeasure measure(Simulation& sim, OverlapFn overlap_of, ForceFn force_of) {
  ImpactMeasure m;
  bool started = false;
  double t_start = 0;
  for (int k = 0; k < 2'000'000; ++k) {
    sim.step();
    const double d = overlap_of(sim);
    if (d > 0) {
      if (!started) {
        started = true;
        t_start = sim.time_s() - 0.5 * sim.dt_s();
      }
      m.delta_max = std::max(m.delta_max, d);
      m.force_max = std::max(m.force_max, force_of(sim));
    } else if (started) {
      m.contact_time = sim.time_s() - 0.5 * sim.dt_s() - t_start;
      return m;
    }
  }
  FAIL("contact did not end");
  return m;
}

void check_within(double got, double want, double rel, const char* what) {
  INFO(what << ": simulated " << got << ", expected " << want);
  CHECK(std::abs(got - want) <= rel * std::abs(want));
}

}  // namespace

TEST_CASE("Hertz sphere-sphere impact, Chung & Ooi test 1", "[hertz]") {
  struct Row { const char* name; double e, nu, rho, d_table, f_table, t_table; };
  const Row rows[] = {{"glass", 48e9, 0.20, 2800, 274e-6, 10.70e3, 40.3e-6},
                      {"limestone", 20e9, 0.25, 2500, 368e-6, 7.11e3, 54.2e-6}};
  for (const auto& row : rows) {
    SECTION(row.name) {
      test::Material mat{row.e, row.nu, row.rho};
      const double r = 0.01, v = 10.0;
      const double m = row.rho * 4.0 / 3.0 * M_PI * r * r * r;
      const auto pc = test::constants(mat, mat);
      const auto th = hertz_theory(m / 2, r / 2, pc.e_star, 2 * v);
      // The table in docs/physics.md was derived from the same formulas: check we read it right.
      check_within(th.delta_max, row.d_table, 0.01, "theory vs table delta_max");
      check_within(th.force_max, row.f_table, 0.01, "theory vs table F_max");
      check_within(th.contact_time, row.t_table, 0.01, "theory vs table t_c");
      Particles p;
      p.add(0, Vec3(-r - 1e-6, 0, 0), r, row.rho, Vec3(v, 0, 0));
      p.add(1, Vec3(r + 1e-6, 0, 0), r, row.rho, Vec3(-v, 0, 0));
      Simulation sim(test::free_space(mat, th.contact_time / 4000), p);
      auto res = measure(
          sim, [&](const Simulation& s) { return 2 * r - (s.particles().x[0] - s.particles().x[1]).norm(); },
          [&](const Simulation& s) { return s.particles().f[0].norm(); });
      check_within(res.delta_max, th.delta_max, 0.01, "delta_max");
      check_within(res.force_max, th.force_max, 0.01, "F_max");
      check_within(res.contact_time, th.contact_time, 0.01, "t_c");
    }
  }
}

TEST_CASE("Hertz sphere-wall impact, Chung & Ooi tests 2 and 3", "[hertz]") {
  struct Row { const char* name; double r, e, nu, rho, v, d_table, f_table, t_table; };
  const Row rows[] = {{"Al alloy", 0.1, 70e9, 0.30, 2699, 0.2, 49.7e-6, 11.37e3, 732e-6},
                      {"Mg alloy", 0.1, 40e9, 0.35, 1800, 0.2, 52.1e-6, 7.23e3, 767e-6},
                      {"Al oxide", 0.0025, 380e9, 0.23, 4000, 3.9, 8.09e-6, 0.615e3, 6.10e-6},
                      {"cast iron", 0.0025, 100e9, 0.25, 7000, 3.9, 17.2e-6, 0.507e3, 13.0e-6}};
  for (const auto& row : rows) {
    SECTION(row.name) {
      // The benchmark's plane is rigid: a wall with a huge modulus gives E* = E/(1-nu^2).
      test::Material mat{row.e, row.nu, row.rho};
      test::Material rigid{1e30, 0.0, 1.0};
      const double m = row.rho * 4.0 / 3.0 * M_PI * std::pow(row.r, 3);
      auto setup = test::free_space(mat, 1.0, 2.0);
      setup.wall_materials = {test::constants(mat, rigid)};
      setup.walls = {test::floor_plane()};
      const auto th = hertz_theory(m, row.r, setup.wall_materials[0].e_star, row.v);
      check_within(th.delta_max, row.d_table, 0.01, "theory vs table delta_max");
      check_within(th.force_max, row.f_table, 0.01, "theory vs table F_max");
      check_within(th.contact_time, row.t_table, 0.01, "theory vs table t_c");
      setup.dt_s = th.contact_time / 4000;
      Particles p;
      p.add(0, Vec3(0, 0, row.r + 1e-9), row.r, row.rho, Vec3(0, 0, -row.v));
      Simulation sim(setup, p);
      auto res = measure(
          sim, [&](const Simulation& s) { return row.r - s.particles().x[0].z(); },
          [&](const Simulation& s) { return s.particles().f[0].norm(); });
      check_within(res.delta_max, th.delta_max, 0.01, "delta_max");
      check_within(res.force_max, th.force_max, 0.01, "F_max");
      check_within(res.contact_time, th.contact_time, 0.01, "t_c");
    }
  }
}
