// dem-iso analysis on analytic response planes whose bands, overlap and best point are known exactly.
#include <catch2/catch.hpp>
#include <limits>
#include <cmath>
#include <random>

#include "calib/surface/iso.hpp"
#include "calib/surface/surface.hpp"
#include "tests/calib/iso_test_util.hpp"

using namespace dd::calib;
using namespace dd::calib::test;

namespace {

// Mass loss 10 - 4 mu_pp, band 8 +- 0.8 -> mu_pp in [0.3, 0.7]; AOR 20 + 20 mu_r, band 30 +- 3 -> mu_r in [0.35, 0.65].
const Fn kMass = [](double x, double) { return 10 - 4 * x; };
const Fn kAor = [](double, double y) { return 20 + 20 * y; };

Measurements one_opening(double slot = 0.15) {
  Measurements m;
  m.source = "analytic";
  OpeningMeasurement om;
  om.slot_width_m = slot;
  om.targets = {target(Observable::mass_loss, 8, 0.8), target(Observable::aor, 30, 3)};
  m.openings.push_back(om);
  return m;
}

// Raster cell 1/200: area errors are at most one cell row along the band perimeter.
constexpr double kAreaTol = 2.0 * 1.4 / 200 * 1.0 / 200 * 200;  // ~0.014, generous
constexpr double kPointTol = 1.0 / 200;                          // one cell

}  // namespace

TEST_CASE("planes on a full grid: bands, overlap area and best point are exact", "[iso]") {
  const auto runs = grid_runs(5, 0.15, 7e5, kMass, kAor);
  const IsoResult r = analyse(runs, one_opening(), IsoOptions{});
  REQUIRE(r.ceds.size() == 1);
  const CedResult& c = r.ceds[0];
  REQUIRE(c.responses.size() == 2);
  CHECK(c.responses[0].surface == "bilinear");
  CHECK(c.responses[0].band_area == Approx(0.4).margin(kAreaTol));
  CHECK(c.responses[1].band_area == Approx(0.3).margin(kAreaTol));
  CHECK(c.overlap_area == Approx(0.12).margin(kAreaTol));
  CHECK(c.overlap_fraction == Approx(0.12).margin(kAreaTol));
  CHECK(c.parts == 1);
  CHECK(c.verdict == OverlapVerdict::unique);
  REQUIRE(c.best.found);
  CHECK(c.best.friction_pp == Approx(0.5).margin(kPointTol));
  CHECK(c.best.rolling_friction == Approx(0.5).margin(kPointTol));
  CHECK(c.best.rms_rel_error < 0.01);
  CHECK(c.best.in_overlap);
  // Planes are reproduced exactly by the thin-plate RBF with its linear part: LOO residuals vanish.
  CHECK(c.responses[0].loo_rms < 1e-8);
}

TEST_CASE("planes on a scattered design use the RBF and give the same overlap", "[iso]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<RunRecord> runs;
  for (int k = 0; k < 40; ++k) {
    RunRecord r;
    r.run_id = "s" + std::to_string(k);
    r.status = RunStatus::ok;
    r.slot_width_m = 0.15;
    r.ced_j_m3 = r.aed_j_m3 = 7e5;
    r.friction_pp = k == 0 ? 0 : k == 1 ? 1 : u(rng);
    r.rolling_friction = k == 0 ? 0 : k == 1 ? 1 : u(rng);
    r.mass_loss_kg = kMass(r.friction_pp, r.rolling_friction);
    r.aor_left_deg = r.aor_right_deg = kAor(r.friction_pp, r.rolling_friction);
    runs.push_back(r);
  }
  const IsoResult r = analyse(runs, one_opening(), IsoOptions{});
  const CedResult& c = r.ceds[0];
  CHECK(c.responses[0].surface == "rbf-tps");
  CHECK(c.overlap_area == Approx(0.12).margin(kAreaTol));
  CHECK(c.verdict == OverlapVerdict::unique);
  CHECK(c.best.friction_pp == Approx(0.5).margin(kPointTol));
  CHECK(c.best.rolling_friction == Approx(0.5).margin(kPointTol));
}

TEST_CASE("a V-shaped response gives an ambiguous two-part overlap", "[iso]") {
  // |mu_pp - 0.5| in [0.2, 0.4] -> two strips of width 0.2; with the AOR band: 2 x 0.2 x 0.3.
  const Fn v = [](double x, double) { return 10 * std::abs(x - 0.5); };
  const auto runs = grid_runs(11, 0.15, 7e5, v, kAor);
  Measurements m = one_opening();
  m.openings[0].targets[0] = target(Observable::mass_loss, 3, 1);
  const CedResult c = analyse(runs, m, IsoOptions{}).ceds[0];
  CHECK(c.parts == 2);
  CHECK(c.verdict == OverlapVerdict::ambiguous);
  CHECK(c.overlap_area == Approx(0.12).margin(kAreaTol));
}

TEST_CASE("contradicting openings give an empty overlap", "[iso]") {
  auto runs = grid_runs(5, 0.15, 7e5, kMass, kAor);
  const auto more = grid_runs(5, 0.12, 7e5, kMass, kAor);
  runs.insert(runs.end(), more.begin(), more.end());
  Measurements m = one_opening();
  OpeningMeasurement om;
  om.slot_width_m = 0.12;
  om.targets = {target(Observable::mass_loss, 4, 0.4)};  // needs mu_pp = 1.5: outside the field
  m.openings.push_back(om);
  const IsoResult r = analyse(runs, m, IsoOptions{});
  CHECK(r.ceds[0].parts == 0);
  CHECK(r.ceds[0].verdict == OverlapVerdict::empty);
  CHECK(r.ceds[0].overlap_area == 0.0);
}

TEST_CASE("unstable and failed runs are masked and counted, not fitted", "[iso]") {
  auto runs = grid_runs(5, 0.15, 7e5, kMass, kAor);
  for (int k = 0; k < 3; ++k) {
    RunRecord bad = runs[size_t(6 + k)];
    bad.run_id = "bad" + std::to_string(k);
    bad.status = k == 0 ? RunStatus::failed : RunStatus::unstable;
    bad.mass_loss_kg = 1000;  // would wreck the band if it were averaged in
    runs.push_back(bad);
  }
  const CedResult c = analyse(runs, one_opening(), IsoOptions{}).ceds[0];
  CHECK(c.n_runs == 28);
  CHECK(c.n_ok == 25);
  CHECK(c.n_failed == 1);
  CHECK(c.n_unstable == 2);
  CHECK(c.masked_ids.size() == 3);
  CHECK(c.overlap_area == Approx(0.12).margin(kAreaTol));
}

TEST_CASE("arching region of an arched opening constrains overlap and best point", "[iso]") {
  // 0.15 m flows everywhere; 0.09 m arches where mu_pp + mu_r > 1.2 (area 0.32).
  auto runs = grid_runs(21, 0.15, 7e5, kMass, kAor);
  const auto arch = grid_runs(21, 0.09, 7e5, kMass, kAor, [](double x, double y) { return x + y > 1.2 ? 1.0 : 0.0; });
  runs.insert(runs.end(), arch.begin(), arch.end());
  Measurements m = one_opening();
  OpeningMeasurement om;
  om.slot_width_m = 0.09;
  om.arched = true;
  m.openings.push_back(om);
  const CedResult c = analyse(runs, m, IsoOptions{}).ceds[0];
  REQUIRE(c.arching.size() == 2);
  CHECK(c.arching[1].region_area == Approx(0.32).margin(0.03));  // grid step 0.05 staircase
  // Overlap = [0.3,0.7] x [0.35,0.65] with x + y > 1.2: triangle-ish part near (0.7, 0.65), area 0.15^2/2.
  CHECK(c.parts == 1);
  CHECK(c.overlap_area == Approx(0.01125).margin(0.006));
  REQUIRE(c.best.found);
  CHECK(c.best.restricted_to_flow_state);
  CHECK(c.best.friction_pp + c.best.rolling_friction >= 1.2 - 0.05);
}

TEST_CASE("several CED values are analysed separately and sorted", "[iso]") {
  auto runs = grid_runs(5, 0.15, 9e5, kMass, kAor);
  const auto low = grid_runs(5, 0.15, 3e5, [](double, double) { return 2.0; }, kAor);
  runs.insert(runs.end(), low.begin(), low.end());
  const IsoResult r = analyse(runs, one_opening(), IsoOptions{});
  REQUIRE(r.ceds.size() == 2);
  CHECK(r.ceds[0].ced_j_m3 == 3e5);
  CHECK(r.ceds[0].verdict == OverlapVerdict::empty);
  CHECK(r.ceds[1].verdict == OverlapVerdict::unique);
}

TEST_CASE("thin-plate RBF reproduces a smooth function with small LOO error", "[rbf]") {
  const auto f = [](double x, double y) { return std::sin(2 * x) + std::cos(1.5 * y); };
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Sample> s;
  for (int k = 0; k < 80; ++k) {
    const double x = u(rng), y = u(rng);
    s.push_back({x, y, f(x, y)});
  }
  const Field field{0, 1, 0, 1};
  const auto surf = fit_surface(s, field, SurfaceKind::rbf);
  double max_err = 0;
  for (int k = 0; k < 200; ++k) {
    const double x = 0.1 + 0.8 * u(rng), y = 0.1 + 0.8 * u(rng);
    max_err = std::max(max_err, std::abs(surf->eval(x, y) - f(x, y)));
  }
  CHECK(max_err < 5e-3);
  const auto loo = rbf_loo_residuals(s, field);
  double rms = 0;
  for (double e : loo) rms += e * e / loo.size();
  CHECK(std::sqrt(rms) < 1e-2);
  // Rippa's closed form equals refitting without the point.
  std::vector<Sample> without(s.begin() + 1, s.end());
  const auto refit = fit_surface(without, field, SurfaceKind::rbf);
  CHECK(loo[0] == Approx(s[0].v - refit->eval(s[0].x, s[0].y)).margin(1e-9));
}

TEST_CASE("bilinear on a non-grid is rejected", "[rbf]") {
  std::vector<Sample> s = {{0, 0, 1}, {1, 0, 1}, {0, 1, 1}};
  CHECK_THROWS_AS(fit_surface(s, Field{0, 1, 0, 1}, SurfaceKind::bilinear), std::runtime_error);
}

TEST_CASE("runs without an AED column value (NaN: not swept) form one group per CED", "[iso]") {
  auto runs = grid_runs(5, 0.15, 9e5, kMass, kAor);
  const auto low = grid_runs(5, 0.15, 0, kMass, kAor);
  runs.insert(runs.end(), low.begin(), low.end());
  for (auto& r : runs) r.aed_j_m3 = std::numeric_limits<double>::quiet_NaN();
  const IsoResult r = analyse(runs, one_opening(), IsoOptions{});
  REQUIRE(r.ceds.size() == 2);
  CHECK(r.ceds[0].ced_j_m3 == 0);
  CHECK(r.ceds[1].ced_j_m3 == 9e5);
  CHECK(r.ceds[0].verdict == OverlapVerdict::unique);
}
