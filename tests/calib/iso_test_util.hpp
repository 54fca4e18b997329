#pragma once
// Builders of synthetic results tables with analytic responses, for the dem-iso tests.
#include <functional>
#include <string>
#include <vector>

#include "calib/table/measurements.hpp"
#include "calib/table/results_table.hpp"

namespace dd::calib::test {

using Fn = std::function<double(double, double)>;  // (mu_pp, mu_r) -> value

/// One ok run per node of an n x n grid over [0,1]^2 at one opening; angles left = right = aor(x, y).
inline std::vector<RunRecord> grid_runs(int n, double slot, double ced, const Fn& mass, const Fn& aor,
                                        const Fn& arching = [](double, double) { return 0.0; }) {
  std::vector<RunRecord> out;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      RunRecord r;
      r.friction_pp = double(i) / (n - 1);
      r.rolling_friction = double(j) / (n - 1);
      r.run_id = "g" + std::to_string(slot) + "_" + std::to_string(ced) + "_" + std::to_string(i) + "_" + std::to_string(j);
      r.status = RunStatus::ok;
      r.slot_width_m = slot;
      r.ced_j_m3 = r.aed_j_m3 = ced;
      r.mass_loss_kg = mass(r.friction_pp, r.rolling_friction);
      r.aor_left_deg = r.aor_right_deg = aor(r.friction_pp, r.rolling_friction);
      r.shear_angle_left_deg = r.shear_angle_right_deg = 80.0;
      r.arching = arching(r.friction_pp, r.rolling_friction) > 0.5;
      out.push_back(r);
    }
  return out;
}

inline Target target(Observable o, double mean, double half, bool use = true) {
  Target t;
  t.observable = o;
  t.mean = mean;
  t.half_width = half;
  t.use = use;
  return t;
}

}  // namespace dd::calib::test
