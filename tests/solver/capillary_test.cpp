// Candidate extension 1: capillary liquid bridges (contact/cohesion_capillary.hpp). Closed forms of Willett et al.
// 2000 and Lian et al. 1993, the touch-to-rupture hysteresis in the pair loop, the neighbour-list reach, the
// checkpoint, a pair held by a bridge under a pull below the contact force and torn apart above it, and momentum.
#include <catch2/catch.hpp>
#include <cmath>
#include <sstream>

#include "solver/case/case_file.hpp"
#include "solver/run/setup.hpp"
#include "tests/solver/test_support.hpp"

using namespace dd;

namespace {

constexpr double kGamma = 0.072, kPhi = 0.01;

/// Willett closed form, written out independently of the header.
double willett(double gap, double r1, double r2, double gamma, double theta_rad, double phi) {
  const double rh = 2 * r1 * r2 / (r1 + r2);
  const double v = phi * 0.5 * (4.0 / 3.0 * M_PI * r1 * r1 * r1 + 4.0 / 3.0 * M_PI * r2 * r2 * r2);
  const double s = gap > 0 ? gap : 0.0;
  const double sh = s * std::sqrt(rh / v);
  return 2 * M_PI * rh * gamma * std::cos(theta_rad) / (1 + 1.05 * sh + 2.5 * sh * sh);
}
double rupture(double r1, double r2, double theta_rad, double phi) {
  const double v = phi * 0.5 * (4.0 / 3.0 * M_PI * (r1 * r1 * r1 + r2 * r2 * r2));
  return (1 + theta_rad / 2) * std::cbrt(v);
}

std::size_t index_of(const Simulation& sim, std::int64_t id) {
  const auto& p = sim.particles();
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.id[i] == id) return i;
  return p.size();
}

/// Moves particle 1 to x = R0 + R1 + gap (particle 0 at the origin) and re-evaluates the forces.
void place(Simulation& sim, double r0, double r1, double gap) {
  auto& p = sim.particles_mut();
  p.x[index_of(sim, 0)] = Vec3::Zero();
  p.x[index_of(sim, 1)] = Vec3(r0 + r1 + gap, 0, 0);
  sim.refresh();
}

/// Force on particle 1 along +x (attraction negative).
double fx1(const Simulation& sim) { return sim.particles().f[index_of(sim, 1)].x(); }

}  // namespace

TEST_CASE("capillary closed forms: contact value, Willett force at a gap, rupture distance", "[capillary]") {
  for (double theta_deg : {0.0, 30.0}) {
    const double th = theta_deg * M_PI / 180;
    const auto c = contact::capillary_constants(true, kGamma, theta_deg, kPhi);
    REQUIRE(c.on);
    for (auto radii : {std::pair<double, double>{0.003, 0.003}, {0.003, 0.0015}}) {
      const double r1 = radii.first, r2 = radii.second;
      DYNAMIC_SECTION("theta " << theta_deg << " R " << r1 << " " << r2) {
        const double rh = contact::capillary_harmonic_radius(r1, r2);
        CHECK(rh == Approx(2 * r1 * r2 / (r1 + r2)));
        const double v = contact::capillary_bridge_volume(r1, r2, kPhi);
        const double f0 = 2 * M_PI * rh * kGamma * std::cos(th);
        // Contact value at touch and in overlap.
        CHECK(contact::willett_force(0.0, rh, v, kGamma, c.cos_theta) == Approx(f0).epsilon(1e-14));
        CHECK(contact::willett_force(-1e-5, rh, v, kGamma, c.cos_theta) == Approx(f0).epsilon(1e-14));
        const double s_rup = rupture(r1, r2, th, kPhi);
        CHECK(contact::capillary_rupture_distance(v, c.rupture_factor) == Approx(s_rup).epsilon(1e-14));
        for (double frac : {0.01, 0.1, 0.5, 0.99}) {
          const double gap = frac * s_rup;
          CHECK(contact::willett_force(gap, rh, v, kGamma, c.cos_theta) ==
                Approx(willett(gap, r1, r2, kGamma, th, kPhi)).epsilon(1e-13));
        }
        // S^ = 1: F = F0 / (1 + 1.05 + 2.5).
        const double s1 = std::sqrt(v / rh);
        CHECK(contact::willett_force(s1, rh, v, kGamma, c.cos_theta) == Approx(f0 / 4.55).epsilon(1e-13));
        // The pair update: zero beyond rupture, and the flag cleared.
        unsigned char bridge = 1;
        CHECK(contact::capillary_pair_force(c, bridge, 1.0001 * s_rup, r1, r2) == 0.0);
        CHECK(bridge == 0);
        bridge = 1;
        CHECK(contact::capillary_pair_force(c, bridge, 0.5 * s_rup, r1, r2) ==
              Approx(willett(0.5 * s_rup, r1, r2, kGamma, th, kPhi)).epsilon(1e-13));
        CHECK(bridge == 1);
      }
    }
  }
  // Strength zero (or the model off) is the base model: the pair loop does not even compile the capillary path in.
  CHECK_FALSE(contact::capillary_constants(true, 0.0, 0.0, kPhi).on);
  CHECK_FALSE(contact::capillary_constants(false, kGamma, 0.0, kPhi).on);
  CHECK(contact::capillary_max_rupture_distance(contact::capillary_constants(false, kGamma, 0, kPhi), 0.003) == 0.0);
}

TEST_CASE("capillary hysteresis in the pair loop: no bridge before the first touch, force until rupture",
          "[capillary]") {
  const double r0 = 0.003, r1 = 0.002, theta_deg = 20, th = theta_deg * M_PI / 180;
  test::Material mat{1e8, 0.3, 2083, 1.0, 0.5, 0.0, 0.0, 0.0};
  auto setup = test::free_space(mat, 1e-6, 0.1);
  setup.capillary = contact::capillary_constants(true, kGamma, theta_deg, kPhi);
  setup.skin_m = 1e-5;  // the list reach is then the rupture distance: a bridged pair must stay listed
  const double s_rup = rupture(r0, r1, th, kPhi);
  REQUIRE(s_rup > 10 * setup.skin_m);
  Particles p;
  p.add(0, Vec3::Zero(), r0, 2083);
  p.add(1, Vec3(r0 + r1 + 0.5 * s_rup, 0, 0), r1, 2083);
  Simulation sim(setup, p);
  // Approaching within s_rup, never touched: no force.
  CHECK(fx1(sim) == 0.0);
  CHECK(sim.pair_count() == 1);  // listed, as the reach covers s_rup
  place(sim, r0, r1, 0.1 * s_rup);
  CHECK(fx1(sim) == 0.0);
  // Touch: Hertz minus the contact value.
  const double delta = 1e-6;
  place(sim, r0, r1, -delta);
  const double e_star = setup.particle_pair.e_star, reff = r0 * r1 / (r0 + r1);
  const double hertz = 4.0 / 3.0 * e_star * std::sqrt(reff) * std::pow(delta, 1.5);
  CHECK(fx1(sim) == Approx(hertz - willett(0, r0, r1, kGamma, th, kPhi)).epsilon(1e-10));
  // Pulled apart: the Willett force at each gap, through neighbour-list rebuilds (history carried by id).
  for (double frac : {0.05, 0.3, 0.7, 0.98}) {
    place(sim, r0, r1, frac * s_rup);
    CHECK(fx1(sim) == Approx(-willett(frac * s_rup, r0, r1, kGamma, th, kPhi)).epsilon(1e-12));
    CHECK(sim.particles().f[index_of(sim, 0)].x() == -fx1(sim));
  }
  // The bridge survives a checkpoint.
  {
    std::stringstream ss;
    sim.save_state(ss);
    Simulation back = Simulation::from_state(setup, ss);
    back.refresh();
    CHECK(fx1(back) == fx1(sim));
    CHECK(fx1(back) < 0.0);
  }
  // Beyond rupture: zero, and it stays broken when they come back within s_rup without touching.
  place(sim, r0, r1, 1.01 * s_rup);
  CHECK(fx1(sim) == 0.0);
  place(sim, r0, r1, 0.5 * s_rup);
  CHECK(fx1(sim) == 0.0);
  // A new touch forms a new bridge.
  place(sim, r0, r1, -delta);
  place(sim, r0, r1, 0.5 * s_rup);
  CHECK(fx1(sim) == Approx(-willett(0.5 * s_rup, r0, r1, kGamma, th, kPhi)).epsilon(1e-12));
}

namespace {

/// Particle 0 hangs under a ceiling (wall SJKR with a large AED, no pair cohesion), particle 1 hangs from it by
/// a liquid bridge; gravity pulls particle 1 with `pull_fraction` times the bridge's contact force. Returns the
/// final gap and the final pair force on particle 1.
std::pair<double, double> hang(double pull_fraction) {
  const double r = 0.003, rho = 2083;
  test::Material mat{1e8, 0.3, rho, 0.3, 0.5, 0.0, 0.0, 0.0};
  test::Material wall = mat;
  wall.ced = 1e6;  // AED: holds particle 0 against ~1e-3 N with an overlap of ~20 um
  auto setup = test::free_space(mat, 2e-6, 0.1);
  setup.cohesion = CohesionModel::kSjkr;
  setup.wall_materials = {test::constants(wall, wall)};
  setup.walls = {test::floor_plane()};  // the plane z = 0 acts as a ceiling
  setup.capillary = contact::capillary_constants(true, kGamma, 0.0, kPhi);
  const double f0 = 2 * M_PI * r * kGamma;  // R_h = R for equal spheres
  const double m = rho * 4.0 / 3.0 * M_PI * r * r * r;
  setup.gravity = Vec3(0, 0, -pull_fraction * f0 / m);
  Particles p;
  p.add(0, Vec3(0, 0, -(r - 2e-5)), r, rho);
  p.add(1, Vec3(0, 0, -(r - 2e-5) - 2 * r + 1e-6), r, rho);
  Simulation sim(setup, p);
  sim.run_steps(30000);  // 0.06 s
  const auto& q = sim.particles();
  const std::size_t i0 = index_of(sim, 0), i1 = index_of(sim, 1);
  return {(q.x[i0] - q.x[i1]).norm() - 2 * r, q.f[i1].z()};
}

}  // namespace

TEST_CASE("a liquid bridge holds a pair under a pull below 2 pi R gamma and breaks above", "[capillary]") {
  const double r = 0.003, s_rup = rupture(r, r, 0.0, kPhi);
  const auto held = hang(0.7);
  CHECK(held.first < 0.0);                                     // still in contact
  CHECK(held.second == Approx(0.7 * 2 * M_PI * r * kGamma).epsilon(0.01));  // pair force balances the pull
  const auto torn = hang(1.3);
  CHECK(torn.first > s_rup);     // pulled beyond the rupture distance
  CHECK(torn.second == 0.0);     // and the bridge is gone
}

TEST_CASE("capillary bridges conserve momentum", "[capillary]") {
  const double r = 0.002, rho = 2083;
  test::Material mat{1e8, 0.3, rho, 0.5, 0.4, 0.1, 0.0, 0.0};
  auto setup = test::free_space(mat, 1e-6, 0.2);
  setup.rolling = RollingModel::kEpsd2;
  setup.capillary = contact::capillary_constants(true, kGamma, 10.0, 0.02);
  Particles p;
  int id = 0;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int c = 0; c < 2; ++c) {
        const Vec3 x(a * 2.3 * r, b * 2.3 * r, c * 2.3 * r);
        const Vec3 centre = Vec3::Constant(1.15 * r);
        const double radius = r * (1.0 - 0.05 * id / 8.0);
        p.add(id, x, radius, rho, -0.025 * (x - centre) / r + Vec3(0.001 * a, -0.002 * b, 0.003 * c),
              Vec3(10.0 * b, 5.0 * c, -3.0 * a));
        ++id;
      }
  Simulation sim(setup, p);
  auto momentum = [&] {
    Vec3 s = Vec3::Zero();
    for (std::size_t i = 0; i < sim.particles().size(); ++i) s += sim.particles().mass[i] * sim.particles().v[i];
    return s;
  };
  const Vec3 p0 = momentum();
  double scale = 0;
  for (std::size_t i = 0; i < sim.particles().size(); ++i)
    scale += sim.particles().mass[i] * sim.particles().v[i].norm();
  sim.run_steps(20000);
  CHECK((momentum() - p0).norm() < 1e-12 * scale);
  // The cluster collided and the bridges kept it together (no particle farther than its rupture reach).
  double max_gap = 0;
  const auto& q = sim.particles();
  for (std::size_t i = 0; i < q.size(); ++i) {
    double nearest = 1e9;
    for (std::size_t j = 0; j < q.size(); ++j)
      if (j != i) nearest = std::min(nearest, (q.x[i] - q.x[j]).norm() - q.radius[i] - q.radius[j]);
    max_gap = std::max(max_gap, nearest);
  }
  CHECK(max_gap < rupture(r, r, 10.0 * M_PI / 180, 0.02));
}

TEST_CASE("capillary case keys: defaults are the base model, ranges checked, strength 0 is off", "[capillary]") {
  const std::string small = std::string(DD_SOURCE_DIR) + "/data/cases/small.toml";
  const CaseConfig base = load_case(small, {});
  CHECK(base.contact.capillary_model == CapillaryModel::kNone);
  CHECK(base.contact.capillary_surface_tension_n_m == 0.072);
  CHECK(base.contact.capillary_contact_angle_deg == 0.0);
  CHECK(base.contact.capillary_liquid_fraction == 0.01);
  CHECK_FALSE(capillary_constants(base).on);
  const CaseConfig wet = load_case(small, {"contact.capillary_model=willett", "contact.capillary_contact_angle_deg=30",
                                           "contact.capillary_liquid_fraction=0.05"});
  const auto c = capillary_constants(wet);
  CHECK(c.on);
  CHECK(c.cos_theta == Approx(std::cos(M_PI / 6)));
  CHECK(c.rupture_factor == Approx(1 + M_PI / 12));
  CHECK(c.liquid_fraction == 0.05);
  CHECK_FALSE(capillary_constants(load_case(small, {"contact.capillary_model=willett",
                                                    "contact.capillary_surface_tension_n_m=0"})).on);
  CHECK_THROWS_WITH(load_case(small, {"contact.capillary_contact_angle_deg=95"}),
                    Catch::Contains("contact.capillary_contact_angle_deg"));
  CHECK_THROWS_WITH(load_case(small, {"contact.capillary_model=rabinovich"}), Catch::Contains("capillary_model"));
}
