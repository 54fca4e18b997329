#pragma once
/// CED limits of the sweep (paper, section 4.2): the lower limit is the CED below which the wide openings flow
/// at every corner of the mu_pp x mu_r field; the upper limit is the CED above which even the lowest-friction
/// corner arches. Found by bisection in log(CED), assuming flow is monotone (less flow with more cohesion).
#include <functional>
#include <vector>

#include "calib/surface/surface.hpp"

namespace dd::calib {

/// Runs (or looks up) one simulation and says whether it flowed. Arguments: mu_pp, mu_r, CED (J/m^3), opening (m).
using FlowOracle = std::function<bool(double, double, double, double)>;

struct CedBoundsOptions {
  Field field;                        ///< corners (x0|x1, y0|y1); the lowest-friction corner is (x0, y0)
  std::vector<double> wide_openings;  ///< m, e.g. {0.12, 0.15}
  double ced_min_j_m3 = 1e4;          ///< bracket: at ced_min everything flows, at ced_max the lowest corner arches
  double ced_max_j_m3 = 1e7;
  double rel_tol = 0.01;              ///< stop when hi / lo - 1 < rel_tol
};

struct CedBounds {
  double lower_j_m3 = 0;  ///< largest CED found at which every corner flows at every wide opening
  double upper_j_m3 = 0;  ///< smallest CED found at which the lowest corner arches at every wide opening
  int evaluations = 0;    ///< oracle calls (each is a simulation)
};

/// Throws InputError when the bracket does not hold (e.g. something already arches at ced_min).
CedBounds find_ced_bounds(const FlowOracle& flows, const CedBoundsOptions& o);

}  // namespace dd::calib
