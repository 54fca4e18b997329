// CED limits by bisection against an analytic flow criterion with known thresholds.
#include <catch2/catch.hpp>

#include "calib/errors.hpp"
#include "calib/sweep/ced_bounds.hpp"

using namespace dd::calib;

namespace {
// Flows when CED < threshold = 4e6 * slot * (1.6 - 0.6 mu_pp - 0.4 mu_r): more friction or a smaller slot arches sooner.
double threshold(double x, double y, double slot) { return 4e6 * slot * (1.6 - 0.6 * x - 0.4 * y); }
const FlowOracle kFlows = [](double x, double y, double ced, double slot) { return ced < threshold(x, y, slot); };
}  // namespace

TEST_CASE("CED bounds bracket the analytic thresholds", "[ced_bounds]") {
  CedBoundsOptions o;
  o.field = Field{0.3, 1.1, 0.4, 1.2};
  o.wide_openings = {0.12, 0.15};
  o.rel_tol = 0.001;
  const CedBounds b = find_ced_bounds(kFlows, o);
  // Lower: the highest-friction corner at the narrower wide opening; upper: lowest corner at the widest opening.
  const double lower = threshold(1.1, 1.2, 0.12), upper = threshold(0.3, 0.4, 0.15);
  CHECK(b.lower_j_m3 <= lower);
  CHECK(b.lower_j_m3 == Approx(lower).epsilon(0.002));
  CHECK(b.upper_j_m3 >= upper);
  CHECK(b.upper_j_m3 == Approx(upper).epsilon(0.002));
  CHECK(b.lower_j_m3 < b.upper_j_m3);
  CHECK(b.evaluations < 200);
}

TEST_CASE("CED bounds reject a bracket that does not hold", "[ced_bounds]") {
  CedBoundsOptions o;
  o.field = Field{0.3, 1.1, 0.4, 1.2};
  o.wide_openings = {0.15};
  o.ced_min_j_m3 = 1e6;  // above the lower threshold: something arches already
  CHECK_THROWS_AS(find_ced_bounds(kFlows, o), InputError);
  o.ced_min_j_m3 = 1e4;
  o.ced_max_j_m3 = 2e5;  // below the upper threshold: the lowest corner still flows
  CHECK_THROWS_AS(find_ced_bounds(kFlows, o), InputError);
}
