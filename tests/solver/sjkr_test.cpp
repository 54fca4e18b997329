// SJKR cohesion: the normal force of a static contact equals Hertz minus CED (pairs) or AED (walls) times the
// contact area, with the areas of LIGGGHTS cohesion_model_sjkr(2); equilibrium overlap against its estimate.
#include <catch2/catch.hpp>
#include <cmath>

#include "tests/solver/test_support.hpp"

using namespace dd;

TEST_CASE("SJKR areas", "[sjkr]") {
  const double ri = 0.003, rj = 0.002;
  for (double delta : {1e-7, 1e-6, 1e-5}) {
    const double reff = contact::effective_radius(ri, rj);
    const double a = contact::sjkr_pair_area(ri + rj - delta, ri, rj);
    // Lens circle: a^2 = R* delta (2 - delta/(R_i+R_j)...) -> 2 pi R* delta for small overlap.
    CHECK(a == Approx(2 * M_PI * reff * delta).epsilon(2 * delta / reff));
    CHECK(contact::sjkr2_pair_area(delta, reff) == Approx(4 * M_PI * reff * delta));
    CHECK(contact::sjkr_wall_area(ri - delta, ri) == Approx(M_PI * (2 * ri * delta - delta * delta)));
  }
  // Exact lens radius for equal spheres: a^2 = R^2 - (d/2)^2.
  CHECK(contact::sjkr_pair_area(0.0059, 0.003, 0.003) == Approx(M_PI * (0.003 * 0.003 - 0.00295 * 0.00295)));
}

TEST_CASE("static pair: force = Hertz - CED * A", "[sjkr]") {
  const double r = 0.003, ced = 7e5;
  for (auto cm : {CohesionModel::kSjkr, CohesionModel::kSjkr2}) {
    for (double delta : {2e-6, 2e-5}) {
      DYNAMIC_SECTION(to_string(cm) << " delta = " << delta) {
        test::Material mat{1e8, 0.3, 2083, 0.2, 0.5, 0.0, 0.0, ced};
        auto setup = test::free_space(mat, 1e-7, 0.1);
        setup.cohesion = cm;
        Particles p;
        p.add(0, Vec3(0, 0, 0), r, 2083);
        p.add(1, Vec3(2 * r - delta, 0, 0), r, 2083);
        Simulation sim(setup, p);  // forces of the initial state are evaluated at construction
        const auto pc = setup.particle_pair;
        const double reff = r / 2;
        const double hertz = 4.0 / 3.0 * pc.e_star * std::sqrt(reff) * std::pow(delta, 1.5);
        const double area = cm == CohesionModel::kSjkr ? contact::sjkr_pair_area(2 * r - delta, r, r)
                                                       : 4 * M_PI * reff * delta;
        const auto& ps = sim.particles();
        const std::size_t i1 = ps.id[0] == 1 ? 0 : 1;
        // Force on particle 1 (at +x) along +x: repulsion positive.
        CHECK(ps.f[i1].x() == Approx(hertz - ced * area).epsilon(1e-10));
        CHECK(ps.f[1 - i1].x() == Approx(-(hertz - ced * area)).epsilon(1e-10));
      }
    }
  }
}

TEST_CASE("static wall contact: force = Hertz - AED * A, AED independent of CED", "[sjkr]") {
  const double r = 0.003, ced = 7e5, aed = 2e5, delta = 1e-5;
  test::Material mat{1e8, 0.3, 2083, 0.2, 0.5, 0.0, 0.0, ced};
  test::Material wall_mat = mat;
  wall_mat.ced = aed;
  auto setup = test::free_space(mat, 1e-7, 0.1);
  setup.cohesion = CohesionModel::kSjkr;
  setup.wall_materials = {test::constants(wall_mat, wall_mat)};
  setup.walls = {test::floor_plane()};
  Particles p;
  p.add(0, Vec3(0, 0, r - delta), r, 2083);
  Simulation sim(setup, p);
  const double e_star = setup.wall_materials[0].e_star;
  const double hertz = 4.0 / 3.0 * e_star * std::sqrt(r) * std::pow(delta, 1.5);
  const double area = M_PI * (r * r - (r - delta) * (r - delta));
  CHECK(sim.particles().f[0].z() == Approx(hertz - aed * area).epsilon(1e-10));
  CHECK(sim.wall_forces()[0].z() == Approx(-(hertz - aed * area)).epsilon(1e-10));
}

TEST_CASE("SJKR equilibrium overlap matches 9 pi^2/4 (CED/E*)^2", "[sjkr]") {
  const double r = 0.003, reff = r / 2;
  for (double ced : {1e5, 7e5}) {
    const double e_star = contact::effective_youngs_modulus(1e8, 0.3, 1e8, 0.3);
    // Root of Hertz(delta) = CED * lens area by bisection.
    double lo = 1e-12, hi = 0.5 * r;
    for (int k = 0; k < 200; ++k) {
      const double mid = 0.5 * (lo + hi);
      const double f = 4.0 / 3.0 * e_star * std::sqrt(reff) * std::pow(mid, 1.5) -
                       ced * contact::sjkr_pair_area(2 * r - mid, r, r);
      (f < 0 ? lo : hi) = mid;
    }
    const double estimate = contact::sjkr_equilibrium_overlap_ratio(ced, e_star, false);
    CHECK(lo / reff == Approx(estimate).epsilon(0.02));
  }
}
