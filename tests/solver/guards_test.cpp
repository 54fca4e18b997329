// Run-time guards of the integrator: a particle leaving the domain and a non-finite state stop the run with a
// PhysicsError that names the particle; the pre-run SJKR check refuses an imploding parameter set.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "solver/case/case_file.hpp"
#include "solver/core/errors.hpp"
#include "solver/run/setup.hpp"
#include "tests/solver/test_support.hpp"

using namespace dd;

TEST_CASE("a particle leaving the domain stops the run", "[guards]") {
  test::Material mat;
  Particles p;
  p.add(42, Vec3(0, 0, 0), 0.001, 2000, Vec3(500, 0, 0));
  Simulation sim(test::free_space(mat, 1e-5, 0.05), p);
  try {
    sim.run_steps(100);
    FAIL("no error");
  } catch (const PhysicsError& e) {
    CHECK_THAT(e.what(), Catch::Contains("particle 42 left the domain"));
  }
}

TEST_CASE("a non-finite state stops the run", "[guards]") {
  test::Material mat;
  Particles p;
  p.add(7, Vec3(0, 0, 0), 0.001, 2000);
  Simulation sim(test::free_space(mat, 1e-5, 0.05), p);
  sim.particles_mut().v[0].x() = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(sim.check_finite(), Catch::Contains("particle 7 has a non-finite"));
  CHECK_THROWS_AS(sim.run_steps(1), PhysicsError);  // a NaN position fails the domain check at the rebuild
}

TEST_CASE("pre-run SJKR implosion check names CED, AED and E", "[guards]") {
  const std::string small = std::string(DD_SOURCE_DIR) + "/data/cases/small.toml";
  CHECK_NOTHROW(check_cohesion_stability(load_case(small, {"contact.ced_j_m3=7e5"})));
  CHECK_THROWS_WITH(check_cohesion_stability(load_case(small, {"contact.ced_j_m3=7e5", "particles.youngs_modulus_pa=5e6"})),
                    Catch::Contains("CED = 700000") && Catch::Contains("E = 5e+06 Pa"));
  // Wall adhesion on its own: a soft wall with a large AED.
  CHECK_THROWS_WITH(check_cohesion_stability(load_case(small, {"contact.ced_j_m3=1e5", "walls.aed_j_m3=2e6",
                                                                "walls.youngs_modulus_pa=5e6"})),
                    Catch::Contains("AED"));
}
