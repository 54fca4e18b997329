// Candidate extension 2: the rolling torque limit feels the adhesive contact, mu_r R* (F + w F_coh)
// (contact.rolling_cohesion_weight w; w = 0 is the base model). Candidate 3, wall adhesion AED independent of CED,
// is checked through the case path here (its Simulation-level check is in sjkr_test.cpp).
#include <catch2/catch.hpp>
#include <cmath>

#include "solver/case/case_file.hpp"
#include "solver/core/errors.hpp"
#include "solver/io/liggghts_export.hpp"
#include "solver/run/setup.hpp"
#include "tests/solver/test_support.hpp"

using namespace dd;

namespace {

/// Saturated rolling torque of a static pair contact (no normal motion) rolling in place: w_i = -w_j, equal
/// levers, so the contact points do not slide and the torque on i is the rolling torque alone.
template <RollingModel R>
double saturated_torque(const contact::PairConstants& pc, double delta, double r, bool reduce) {
  contact::ContactGeometry g;
  g.n = Vec3::UnitZ();
  g.delta = delta;
  g.r_eff = r / 2;
  g.m_eff = 1e-4;
  g.lever_i = g.lever_j = r - delta / 2;
  g.cohesion_area = contact::sjkr_pair_area(2 * r - delta, r, r);
  g.rolling_inertia = 1e-9;
  const contact::ContactMotion m{Vec3::Zero(), Vec3(0, 50.0, 0), Vec3(0, -50.0, 0)};
  contact::ContactHistory h;
  contact::ContactResult res;
  for (int k = 0; k < 2000; ++k) res = contact::evaluate_contact<R, CohesionModel::kSjkr>(pc, g, m, h, 1e-5, reduce);
  CHECK((res.torque_i + res.torque_j).norm() <= 1e-12 * res.torque_i.norm());
  CHECK(res.torque_i.y() < 0.0);  // against the rolling direction
  return res.torque_i.norm();
}

}  // namespace

TEST_CASE("rolling limit with cohesion weight: saturated torque = mu_r R* (F + w F_coh)", "[rolling][candidate]") {
  const double r = 0.003, delta = 2e-5, ced = 5e5, mu_r = 0.3;
  test::Material mat{1e8, 0.3, 2083, 1.0, 0.5, mu_r, 0.0, ced};
  contact::PairConstants pc = test::constants(mat, mat);
  const double reff = r / 2;
  const double f_el = 4.0 / 3.0 * pc.e_star * std::sqrt(reff) * std::pow(delta, 1.5);  // k_n delta, no damping
  const double f_coh = ced * contact::sjkr_pair_area(2 * r - delta, r, r);
  for (double w : {0.0, 1.0, 2.0}) {
    pc.rolling_cohesion_weight = w;
    DYNAMIC_SECTION("w = " << w) {
      const double expected = mu_r * reff * (f_el + w * f_coh);
      CHECK(saturated_torque<RollingModel::kEpsd2>(pc, delta, r, false) == Approx(expected).epsilon(1e-12));
      CHECK(saturated_torque<RollingModel::kCdt>(pc, delta, r, false) == Approx(expected).epsilon(1e-12));
      CHECK(saturated_torque<RollingModel::kEpsd>(pc, delta, r, false) == Approx(expected).epsilon(1e-12));
      // With tangential_reduce the base limit is |F_hd - F_coh|; the weight adds on top (CDT keeps k_n delta).
      CHECK(saturated_torque<RollingModel::kEpsd2>(pc, delta, r, true) ==
            Approx(mu_r * reff * (std::abs(f_el - f_coh) + w * f_coh)).epsilon(1e-12));
    }
  }
}

TEST_CASE("rolling limit with cohesion weight at a wall uses the AED", "[rolling][candidate]") {
  const double r = 0.003, ced = 7e5, aed = 2e5, mu_r = 0.3, w = 2.0;
  test::Material mat{1e8, 0.3, 2083, 1.0, 0.0, mu_r, 0.0, ced};  // no sliding friction: torque = rolling only
  test::Material wall_mat = mat;
  wall_mat.ced = aed;
  auto setup = test::free_space(mat, 1e-7, 0.1);
  setup.cohesion = CohesionModel::kSjkr;
  setup.rolling = RollingModel::kEpsd2;
  setup.wall_materials = {test::constants(wall_mat, wall_mat)};
  setup.wall_materials[0].rolling_cohesion_weight = w;
  setup.walls = {test::floor_plane()};
  Particles p;
  p.add(0, Vec3(0, 0, r - 1e-5), r, 2083, Vec3::Zero(), Vec3(0, 2000.0, 0));
  Simulation sim(setup, p);
  sim.run_steps(40);  // saturates after a few steps; the normal motion is negligible
  const double delta = r - sim.particles().x[0].z();
  const double e_star = setup.wall_materials[0].e_star;
  const double f_el = 4.0 / 3.0 * e_star * std::sqrt(r) * std::pow(delta, 1.5);
  const double f_coh = aed * M_PI * (r * r - (r - delta) * (r - delta));
  // The particle moves a little along z: F_hd includes the damping only if e < 1 (here e = 1).
  CHECK(sim.particles().t[0].norm() == Approx(mu_r * r * (f_el + w * f_coh)).epsilon(1e-9));
}

TEST_CASE("case keys of the candidates: rolling_cohesion_weight and AED reach the pair constants",
          "[candidate]") {
  const std::string small = std::string(DD_SOURCE_DIR) + "/data/cases/small.toml";
  const CaseConfig base = load_case(small, {"contact.ced_j_m3=7e5"});
  CHECK(base.contact.rolling_cohesion_weight == 0.0);
  CHECK(particle_pair_constants(base).rolling_cohesion_weight == 0.0);
  const CaseConfig c = load_case(small, {"contact.ced_j_m3=7e5", "contact.rolling_cohesion_weight=1.5",
                                         "walls.aed_j_m3=2e5", "walls.flaps.aed_j_m3=3e4"});
  CHECK(particle_pair_constants(c).rolling_cohesion_weight == 1.5);
  CHECK(wall_pair_constants(c, c.walls_lower_box).rolling_cohesion_weight == 1.5);
  // Candidate 3: wall adhesion decoupled from cohesion (AED = -1 means CED).
  CHECK(particle_pair_constants(c).ced_j_m3 == 7e5);
  CHECK(wall_pair_constants(c, c.walls_upper_box).ced_j_m3 == 2e5);
  CHECK(wall_pair_constants(c, c.walls_flaps).ced_j_m3 == 3e4);
  CHECK(wall_pair_constants(base, base.walls_upper_box).ced_j_m3 == 7e5);
  CHECK_THROWS_WITH(load_case(small, {"contact.rolling_cohesion_weight=6"}),
                    Catch::Contains("contact.rolling_cohesion_weight"));
}

TEST_CASE("LIGGGHTS export refuses the candidates it cannot express", "[candidate][liggghts]") {
  const std::string small = std::string(DD_SOURCE_DIR) + "/data/cases/small.toml";
  const std::string dir = "candidate_export_refused";
  CHECK_THROWS_WITH(io::export_liggghts(load_case(small, {"contact.capillary_model=willett"}), dir, {}),
                    Catch::Contains("contact.capillary_model"));
  CHECK_THROWS_WITH(io::export_liggghts(load_case(small, {"contact.ced_j_m3=7e5", "contact.rolling_cohesion_weight=1"}),
                                        dir, {}),
                    Catch::Contains("contact.rolling_cohesion_weight"));
  CHECK_THROWS_AS(io::export_liggghts(load_case(small, {"contact.capillary_model=willett"}), dir, {}), ConfigError);
  // Also at kappa = 0, where it is SJKR: the deck would name a model the case does not.
  CHECK_THROWS_WITH(io::export_liggghts(load_case(small, {"contact.cohesion_model=sjkr_consolidation"}), dir, {}),
                    Catch::Contains("contact.cohesion_model = \"sjkr_consolidation\""));
}
