#pragma once
/// `dem-sweep bounds`: the CED limits of a design's mu_pp x mu_r field (find_ced_bounds, ced_bounds.hpp) with a
/// real solver as the oracle. Each oracle call is one dem-run at (mu_pp, mu_r, CED, opening), stored as
/// DIR/runs/<id>.h5 under the same run id scheme as a planned sweep, so an interrupted or repeated search reuses
/// every finished run (the bisection is deterministic, so it asks for the same parameter sets again).
#include <string>
#include <vector>

#include "calib/sweep/ced_bounds.hpp"
#include "calib/sweep/design.hpp"
#include "calib/sweep/runner.hpp"

namespace dd::calib {

struct BoundsOptions {
  std::string dir;                    ///< output folder (runs/, logs/, bounds.csv)
  std::vector<double> wide_openings;  ///< m; empty = every opening of the design
  double ced_min_j_m3 = 1e4;          ///< bracket, J/m^3
  double ced_max_j_m3 = 1e7;
  double rel_tol = 0.05;              ///< stop when hi / lo - 1 < rel_tol
  RunOptions run;                     ///< solver, threads (procs is not used: the bisection is sequential)
};

struct BoundsResult {
  CedBounds bounds;
  Field field;                        ///< mu_pp x mu_r corners used
  std::vector<double> wide_openings;  ///< m
  int solver_runs = 0;                ///< runs started in this call (the rest came from DIR/runs)
};

/// Field of a design: min/max of the values (or the range) of the axes whose keys end in friction_pp and
/// rolling_friction. Throws InputError naming the design file when either is missing.
Field design_field(const Design& d);

/// Runs the search. Grid axes other than mu_pp, mu_r, CED and the opening must have one value (held fixed);
/// axes tied to the CED key (AED) follow it. Throws InputError on a bad design or bracket, RunError when a
/// solver run fails or is unstable. Every oracle call is appended to DIR/bounds.csv.
BoundsResult run_ced_bounds(const Design& d, const BoundsOptions& o);

}  // namespace dd::calib
