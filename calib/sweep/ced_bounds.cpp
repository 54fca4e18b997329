#include "calib/sweep/ced_bounds.hpp"

#include <cmath>
#include <string>

#include "calib/errors.hpp"

namespace dd::calib {

namespace {

/// Bisection in log space for a predicate false at lo and true at hi; returns the last (false, true) pair.
std::pair<double, double> bisect(const std::function<bool(double)>& p, double lo, double hi, double rel_tol) {
  while (hi / lo - 1 > rel_tol) {
    const double mid = std::sqrt(lo * hi);
    (p(mid) ? hi : lo) = mid;
  }
  return {lo, hi};
}

}  // namespace

CedBounds find_ced_bounds(const FlowOracle& flows, const CedBoundsOptions& o) {
  if (o.wide_openings.empty()) throw InputError("", "CED bounds need at least one wide opening");
  if (!(o.ced_min_j_m3 > 0) || !(o.ced_max_j_m3 > o.ced_min_j_m3))
    throw InputError("", "CED bracket must satisfy 0 < ced_min < ced_max");
  CedBounds b;
  const double xs[] = {o.field.x0, o.field.x1}, ys[] = {o.field.y0, o.field.y1};
  // Some corner at some wide opening arches (the negation of "all flow").
  auto some_arches = [&](double ced) {
    for (double s : o.wide_openings)
      for (double x : xs)
        for (double y : ys) {
          ++b.evaluations;
          if (!flows(x, y, ced, s)) return true;
        }
    return false;
  };
  auto lowest_arches = [&](double ced) {
    for (double s : o.wide_openings) {
      ++b.evaluations;
      if (flows(o.field.x0, o.field.y0, ced, s)) return false;
    }
    return true;
  };
  if (some_arches(o.ced_min_j_m3))
    throw InputError("", "a corner already arches at ced_min = " + std::to_string(o.ced_min_j_m3) + " J/m3");
  if (!lowest_arches(o.ced_max_j_m3))
    throw InputError("", "the lowest-friction corner still flows at ced_max = " + std::to_string(o.ced_max_j_m3) + " J/m3");
  b.lower_j_m3 = bisect(some_arches, o.ced_min_j_m3, o.ced_max_j_m3, o.rel_tol).first;
  b.upper_j_m3 = bisect(lowest_arches, o.ced_min_j_m3, o.ced_max_j_m3, o.rel_tol).second;
  return b;
}

}  // namespace dd::calib
