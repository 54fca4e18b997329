#include <catch2/catch.hpp>

#include <cmath>

#include "postproc/fit/line_fit.hpp"

using namespace dd::postproc;

TEST_CASE("least squares recovers an exact line and its angle", "[postproc][fit]") {
  std::vector<double> u, v;
  for (int i = 0; i < 20; ++i) {
    u.push_back(i * 0.01);
    v.push_back(0.5 + std::tan(30.0 * M_PI / 180.0) * i * 0.01);
  }
  const LineFit f = fit_least_squares(u, v);
  REQUIRE(f.ok);
  CHECK(slope_angle_deg(f.slope) == Approx(30.0).margin(1e-9));
  CHECK(f.r2 == Approx(1.0));
  CHECK(f.n_inliers == 20);
}

TEST_CASE("robust fit ignores 20 % gross outliers that tilt least squares", "[postproc][fit]") {
  std::vector<double> u, v;
  for (int i = 0; i < 100; ++i) {
    u.push_back(i);
    double y = -1.5 * i + 0.3 * std::sin(i * 1.7);
    if (i % 5 == 0) y += 40.0;  // reflections / loose grains above the surface
    v.push_back(y);
  }
  const LineFit ls = fit_least_squares(u, v);
  const LineFit rb = fit_robust(u, v, 0.5);
  REQUIRE(rb.ok);
  CHECK(std::abs(rb.slope + 1.5) < 0.01);
  CHECK(std::abs(ls.intercept - rb.intercept) > 5.0);  // least squares is pulled up by the outliers
  CHECK(rb.n_inliers == 80);
  CHECK(slope_angle_uncertainty_deg(rb.slope, rb.slope_stderr) < 0.1);
}

TEST_CASE("too few points give no fit", "[postproc][fit]") {
  CHECK_FALSE(fit_robust({1, 2}, {1, 2}, 0.1).ok);
  CHECK_FALSE(fit_least_squares({1, 1, 1}, {1, 2, 3}).ok);
}
