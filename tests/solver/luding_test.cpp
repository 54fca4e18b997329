// Luding's elasto-plastic adhesive contact (contact/cohesion_luding.hpp; docs/physics.md): the force-overlap loop of
// one contact under loading, unloading and re-loading against the closed form, the pull-off force, the energy
// dissipated per cycle, the model in the pair loop (momentum, invariance, state through rebuilds and checkpoints),
// its case keys, and a cohesive bed through dem-run that holds where the same bed without adhesion flows.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <sys/wait.h>
#include <vector>

#include "solver/case/case_file.hpp"
#include "solver/contact/contact_law.hpp"
#include "solver/core/errors.hpp"
#include "solver/io/h5.hpp"
#include "solver/run/setup.hpp"
#include "tests/solver/test_support.hpp"

using namespace dd;
namespace fs = std::filesystem;

namespace {

constexpr double kK1 = 1e4, kK2 = 5e4, kKc = 2e4;  // N/m

/// Luding's piecewise force at overlap d for a contact loaded to d_max before (d <= d_max), N: the closed form.
double closed_form(double d, double d_max) {
  const double d0 = (1 - kK1 / kK2) * d_max;
  return std::max(kK2 * (d - d0), -kKc * d);
}

/// One pair contact with no damping, friction or rolling, evaluated at prescribed overlaps (quasi-static).
struct Probe {
  contact::PairConstants pc;
  contact::ContactHistory h;
  double state = 0.0;
  Probe() {
    test::Material m;  // restitution 1: no damping
    pc = test::constants(m, m);
    pc.luding_k1_n_m = kK1;
    pc.luding_k2_n_m = kK2;
    pc.luding_kc_n_m = kKc;
  }
  /// Normal force on i along n (positive repulsive), N.
  double at(double delta) {
    contact::ContactGeometry g;
    g.n = Vec3::UnitZ();
    g.delta = delta;
    g.r_eff = 0.002;
    g.m_eff = 1e-4;
    g.lever_i = g.lever_j = 0.004 - 0.5 * delta;
    const contact::ContactMotion mo{Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
    const auto r = contact::evaluate_contact_model<RollingModel::kNone, contact::LudingCohesion>(pc, g, mo, h, state,
                                                                                                1e-6, false);
    return r.force_i.z();
  }
};

}  // namespace

TEST_CASE("Luding contact: loading, unloading and re-loading follow the closed form", "[luding]") {
  Probe p;
  const double d_max = 2e-5;
  const int n = 400;
  for (int k = 1; k <= n; ++k) {  // loading: k1 delta, delta_max follows
    const double d = d_max * k / n;
    CHECK(p.at(d) == Approx(kK1 * d).epsilon(1e-12));
    CHECK(p.state == Approx(d).epsilon(1e-15));
  }
  const double d_min = (kK2 - kK1) / (kK2 + kKc) * d_max;
  const int k_turn = 3 * n / 5;  // unloading on k2 to 0.6 d_max, above delta_min = 4/7 d_max
  for (int k = n - 1; k >= k_turn; --k) {
    const double d = d_max * k / n;
    CHECK(p.at(d) == Approx(closed_form(d, d_max)).epsilon(1e-10).margin(1e-12));
    CHECK(p.state == d_max);
  }
  REQUIRE(0.6 * d_max > d_min);
  for (int k = k_turn + 1; k <= n; ++k) {  // re-loading on the same k2 branch, back to k1 d_max
    const double d = d_max * k / n;
    CHECK(p.at(d) == Approx(closed_form(d, d_max)).epsilon(1e-10).margin(1e-12));
  }
  CHECK(p.at(d_max) == Approx(kK1 * d_max).epsilon(1e-10));
  const double d2 = 1.5 * d_max;  // beyond the old maximum: loading again, a new maximum
  CHECK(p.at(d2) == Approx(kK1 * d2).epsilon(1e-12));
  CHECK(p.state == d2);
  // Unloading onto the adhesive branch: -kc delta, delta_max following the overlap; re-loading from there takes the
  // k2 branch through the current point.
  const double d_a = 0.3 * (kK2 - kK1) / (kK2 + kKc) * d2;
  for (int k = 1; k <= n; ++k) p.at(d2 + (d_a - d2) * k / n);
  CHECK(p.at(d_a) == Approx(-kKc * d_a).epsilon(1e-12));
  const double d_max_a = (kK2 + kKc) / (kK2 - kK1) * d_a;
  CHECK(p.state == Approx(d_max_a).epsilon(1e-12));
  const double d_b = 1.2 * d_a;
  CHECK(p.at(d_b) == Approx(kK2 * (d_b - (1 - kK1 / kK2) * d_max_a)).epsilon(1e-10));
}

TEST_CASE("Luding contact: the pull-off force grows with the largest overlap, and the cycle's dissipation",
          "[luding]") {
  for (double d_max : {1e-5, 2e-5, 4e-5}) {
    Probe p;
    const int n = 20000;
    double work_in = 0.0, work_out = 0.0, f_prev = 0.0, f_min = 0.0;
    for (int k = 1; k <= n; ++k) {  // trapezoid sums of F d(delta); exact up to the kinks of the piecewise force
      const double f = p.at(d_max * k / n);
      work_in += 0.5 * (f + f_prev) * d_max / n;
      f_prev = f;
    }
    for (int k = n - 1; k >= 0; --k) {
      const double d = d_max * k / n;
      const double f = k > 0 ? p.at(d) : 0.0;  // at delta = 0 the contact ends
      work_out += 0.5 * (f + f_prev) * d_max / n;
      f_min = std::min(f_min, f);
      f_prev = f;
    }
    const double pull_off = contact::luding_pull_off_force(kK1, kK2, kKc, d_max);
    CHECK(pull_off == Approx(kKc * (kK2 - kK1) / (kK2 + kKc) * d_max));
    CHECK(-f_min == Approx(pull_off).epsilon(2e-4));  // the grid's closest point to delta_min
    CHECK(work_in == Approx(0.5 * kK1 * d_max * d_max).epsilon(1e-6));
    const double dissipated = work_in - work_out;
    CHECK(dissipated == Approx(contact::luding_cycle_dissipation(kK1, kK2, kKc, d_max)).epsilon(1e-4));
    CHECK(dissipated > 0.5 * kK1 * d_max * d_max * (1 - kK1 / kK2));  // more than the plastic loss alone
  }
  // k2 = k1: elastic, no plastic overlap and no adhesion.
  CHECK(contact::luding_pull_off_force(kK1, kK1, kKc, 1e-5) == 0.0);
  CHECK(contact::luding_cycle_dissipation(kK1, kK1, kKc, 1e-5) == Approx(0.0).margin(1e-20));
}

namespace {

/// Two equal spheres in free space approaching head-on at `speed` (m/s each), Luding pairs without damping.
Simulation head_on(double speed, double kc) {
  test::Material m;  // restitution 1: no viscous damping
  auto setup = test::free_space(m, 1e-6, 0.1);
  setup.cohesion = CohesionModel::kLuding;
  setup.particle_pair.luding_k1_n_m = kK1;
  setup.particle_pair.luding_k2_n_m = kK2;
  setup.particle_pair.luding_kc_n_m = kKc * (kc > 0 ? 1 : 0);
  Particles p;
  p.add(0, Vec3(-0.00201, 0, 0), 0.002, 2500, Vec3(speed, 0, 0));  // a gap of 20 um
  p.add(1, Vec3(0.00201, 0, 0), 0.002, 2500, Vec3(-speed, 0, 0));
  return Simulation(setup, p);
}

double speed_of(const Simulation& s, std::int64_t id) {
  const auto& p = s.particles();
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.id[i] == id) return p.v[i].x();
  return 0.0;
}

}  // namespace

TEST_CASE("Luding pair in the solver: restitution sqrt(k1/k2) without adhesion, momentum kept, state resumed",
          "[luding]") {
  // Luding 2008: the hysteretic spring alone gives e = sqrt(k1/k2), whatever the impact speed.
  for (double v : {0.05, 0.2}) {
    Simulation s = head_on(v, 0.0);
    s.run_steps(2000);  // contact lasts pi sqrt(m*/k1)/2 + pi sqrt(m*/k2)/2, about 0.15 ms
    const double v0 = speed_of(s, 0), v1 = speed_of(s, 1);
    CHECK(v1 - v0 == Approx(2 * v * std::sqrt(kK1 / kK2)).epsilon(0.01));
    CHECK(v0 + v1 == Approx(0.0).margin(1e-12 * v));  // equal masses: momentum zero
  }
  // With adhesion the pair sticks: the work to pull it apart, (kc d_min)^2/(2 k2) + kc d_min^2/2, exceeds the
  // elastic energy returned, k1^2 d_max^2/(2 k2) (both scale with d_max^2: at any impact speed).
  {
    Simulation s = head_on(0.05, 1.0);
    bool apart = false;
    for (int k = 0; k < 100; ++k) {
      s.run_steps(200);
      apart |= (s.particles().x[0] - s.particles().x[1]).norm() >= 0.004;
    }
    CHECK_FALSE(apart);
    CHECK(speed_of(s, 0) + speed_of(s, 1) == Approx(0.0).margin(1e-12));
  }
  // The largest overlap is contact state: a checkpoint taken while the pair unloads resumes bit for bit.
  Simulation a = head_on(0.2, 1.0);
  a.run_steps(170);  // contact at step 50, deepest at about 150: unloading on the k2 branch
  CHECK(test::resumes_bit_for_bit(a, 3000));
}

TEST_CASE("Luding case keys: ranges, k2 >= k1, the time-step check, and no LIGGGHTS export", "[luding]") {
  const std::string small = std::string(DD_SOURCE_DIR) + "/data/cases/small.toml";
  const CaseConfig c = load_case(small, {"contact.cohesion_model=luding", "contact.luding_adhesion_stiffness_n_m=3e4"});
  CHECK(c.contact.cohesion_model == CohesionModel::kLuding);
  const auto pc = particle_pair_constants(c);
  CHECK(pc.luding_k1_n_m == 1e4);
  CHECK(pc.luding_k2_n_m == 5e4);
  CHECK(pc.luding_kc_n_m == 3e4);
  CHECK_NOTHROW(check_cohesion_stability(c));
  CHECK_THROWS_WITH(load_case(small, {"contact.luding_loading_stiffness_n_m=0"}),
                    Catch::Contains("contact.luding_loading_stiffness_n_m"));
  CHECK_THROWS_WITH(load_case(small, {"contact.luding_adhesion_stiffness_n_m=-1"}),
                    Catch::Contains("contact.luding_adhesion_stiffness_n_m"));
  CHECK_THROWS_WITH(load_case(small, {"contact.luding_unloading_stiffness_n_m=5e3"}),
                    Catch::Contains("must be at least contact.luding_loading_stiffness_n_m"));
  CHECK_THROWS_WITH(check_cohesion_stability(load_case(small, {"contact.cohesion_model=luding",
                                                                "contact.luding_unloading_stiffness_n_m=1e8"})),
                    Catch::Contains("time step") && Catch::Contains("contact.luding_unloading_stiffness_n_m"));
}

namespace {

const fs::path kSmokeDir = fs::path(DD_BINARY_DIR) / "tests" / "solver" / "luding_smoke";

/// A small bed (300 spheres) of the scaled-down case through dem-run; returns the run's mass loss / initial mass.
double mass_loss_fraction(const std::string& name, const std::string& sets) {
  const std::string out = (kSmokeDir / (name + ".h5")).string();
  const std::string cmd = std::string(DEM_RUN_EXE) + " " + DD_SOURCE_DIR + "/data/cases/small.toml --threads 2 " +
                          "--quiet --set fill.particle_count=300 --set time.flow_time_s=0.3 " + sets + " --out " +
                          out + " > " + (kSmokeDir / (name + ".log")).string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 0);
  auto f = h5::open_file(out);
  auto s = h5::open_group(f, "summary");
  return h5::read_attr_double(s, "mass_loss_kg") / h5::read_attr_double(s, "mass_initial_kg");
}

}  // namespace

TEST_CASE("dem-run with Luding's contact: an adhesive bed holds where the same bed without adhesion flows",
          "[luding][drawdown]") {
  fs::remove_all(kSmokeDir);
  fs::create_directories(kSmokeDir);
  const double free_flow = mass_loss_fraction("none", "--set contact.cohesion_model=none");
  // Soft loading and stiff unloading: a pull-off force of about 50 times the load a contact has carried.
  const double adhesive = mass_loss_fraction("adhesive", "--set contact.cohesion_model=luding "
                                                         "--set contact.luding_loading_stiffness_n_m=1e3 "
                                                         "--set contact.luding_unloading_stiffness_n_m=1e5 "
                                                         "--set contact.luding_adhesion_stiffness_n_m=1e5");
  INFO("mass loss fractions: none " << free_flow << ", luding " << adhesive);
  CHECK(free_flow > 0.35);  // 0.54 at one thread
  CHECK(adhesive < 0.2);    // 0.10 at one thread
}
