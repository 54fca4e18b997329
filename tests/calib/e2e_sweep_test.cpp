// Scaled-down end-to-end sweep with the REAL solver (dem-run) and the real angles (dd_postproc via the angles
// bridge): 2 mu_pp x 2 mu_r x 2 openings at CED 0 on data/cases/small.toml, 0.4 s of flow from one shared settled
// packing. Tag [e2e]; CTest label e2e (about a minute on 2 cores). Physical expectations asserted:
//  - a wider slot discharges at least as much in the same time (Beverloo: rate grows with (W - k d)^1.5);
//  - without cohesion the 50 mm slot (6 particle diameters) flows at every friction of the field;
//  - a flowing run leaves a heap in the lower box whose angle of repose is measurable on both sides;
//  - more rolling friction gives a steeper heap (AOR at mu_r 0.5 above mu_r 0.1; roughest above smoothest corner).
// Runs use 1 thread each (results are reproducible per thread count), 2 at a time.
#include <hdf5.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "calib/sweep/collect.hpp"
#include "calib/sweep/design.hpp"
#include "calib/sweep/manifest.hpp"
#include "calib/sweep/runner.hpp"

using namespace dd::calib;
namespace fs = std::filesystem;

namespace {

constexpr double kArchingFraction = 0.1;  ///< output.arching_mass_fraction default: arching = loss < 10 % of initial

double summary_attr(const std::string& h5, const char* name) {
  const hid_t f = H5Fopen(h5.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t g = H5Gopen2(f, "summary", H5P_DEFAULT);
  const hid_t a = H5Aopen(g, name, H5P_DEFAULT);
  double v = std::nan("");
  H5Aread(a, H5T_NATIVE_DOUBLE, &v);
  H5Aclose(a);
  H5Gclose(g);
  H5Fclose(f);
  return v;
}

/// data/cases/small.toml with the settled packing reused (no fill or settling per run).
std::string case_with_packing(const fs::path& dir, const std::string& packing) {
  std::ifstream in(fs::path(DD_SOURCE_DIR) / "data" / "cases" / "small.toml");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const size_t at = text.find("[fill]\n");
  REQUIRE(at != std::string::npos);
  text.insert(at + 7, "packing_file = \"" + packing + "\"\n");
  const fs::path p = dir / "small_packed.toml";
  std::ofstream(p) << text;
  return p.string();
}

struct Key {
  double mu_pp, mu_r;
  bool operator<(const Key& o) const { return mu_pp < o.mu_pp || (mu_pp == o.mu_pp && mu_r < o.mu_r); }
};

}  // namespace

TEST_CASE("end-to-end sweep with the real solver and angles on the scaled-down case", "[e2e][real-solver]") {
  const fs::path d = fs::path(DD_BINARY_DIR) / "tests" / "calib" / "e2e";
  fs::remove_all(d);
  fs::create_directories(d);
  const std::string packing = (d / "packing.h5").string();
  const std::string settle = std::string("'") + DEM_RUN + "' " + DD_SOURCE_DIR + "/data/cases/small.toml --threads 1 "
                             "--set time.flow_time_s=0.005 --quiet --out " + (d / "settle.h5").string() +
                             " --save-packing " + packing + " > " + (d / "settle.log").string() + " 2>&1";
  REQUIRE(std::system(settle.c_str()) == 0);
  const std::string base = case_with_packing(d, packing);
  std::ofstream(d / "design.toml") << "base_case = \"" << base << "\"\nopenings = [0.03, 0.05]\n"
      "[[axis]]\nkey = \"contact.friction_pp\"\nvalues = [0.3, 0.7]\n"
      "[[axis]]\nkey = \"contact.rolling_friction\"\nvalues = [0.1, 0.5]\n"
      "[[axis]]\nkey = \"contact.ced_j_m3\"\nvalues = [0]\n"
      "[[axis]]\nkey = \"time.flow_time_s\"\nvalues = [0.4]\n";
  const Manifest m = plan(read_design((d / "design.toml").string()), (d / "s").string());
  REQUIRE(m.rows.size() == 8);
  RunOptions o;
  o.solver = DEM_RUN;
  o.procs = 2;
  o.threads = 1;
  o.progress = false;
  const SweepSummary s = run_sweep(m, o);
  CHECK(s.ok == 8);
  AngleOptions angles;
  angles.band_width_diameters = 0.5;  // the small rig's slopes span few particle diameters (docs/calibration.md)
  collect_to_csv(m, angles);
  const auto rows = read_results_csv((d / "s" / "results.csv").string());
  REQUIRE(rows.size() == m.rows.size());
  std::map<Key, const RunRecord*> narrow, wide;
  for (size_t i = 0; i < rows.size(); ++i) {
    const RunRecord& r = rows[i];
    INFO("run " << r.run_id << " slot " << r.slot_width_m << " mu_pp " << r.friction_pp << " mu_r "
                << r.rolling_friction << " mass " << r.mass_loss_kg << " aor " << r.aor_left_deg << "/"
                << r.aor_right_deg << " shear " << r.shear_angle_left_deg << "/" << r.shear_angle_right_deg
                << " flags " << r.angle_flags << " msg " << r.message);
    std::printf("e2e: slot %.2f mu_pp %.1f mu_r %.1f mass %.4f kg %s aor %.1f/%.1f shear %.1f/%.1f [%s]\n",
                r.slot_width_m, r.friction_pp, r.rolling_friction, r.mass_loss_kg, r.arching ? "arching" : "flow",
                r.aor_left_deg, r.aor_right_deg, r.shear_angle_left_deg, r.shear_angle_right_deg, r.angle_flags.c_str());
    CHECK(r.run_id == m.rows[i].run_id);
    CHECK(r.status == RunStatus::ok);
    CHECK(r.ced_j_m3 == 0);
    REQUIRE(std::isfinite(r.mass_loss_kg));
    CHECK(r.mass_loss_kg >= 0);
    const double m0 = summary_attr(run_file(m.dir, r.run_id), "mass_initial_kg");
    CHECK(r.mass_loss_kg <= m0);
    CHECK(r.arching == (r.mass_loss_kg < kArchingFraction * m0));  // flow_state consistent with the mass loss
    if (!r.arching) {
      CHECK(std::isfinite(r.aor_left_deg));
      CHECK(std::isfinite(r.aor_right_deg));
      // After 0.4 s the heap is still growing (low, 0-30 deg); never steeper than a free-standing granular slope.
      CHECK(r.aor_left_deg >= 0);
      CHECK(r.aor_left_deg < 60);
      CHECK(r.aor_right_deg >= 0);
      CHECK(r.aor_right_deg < 60);
    }
    for (double a : {r.shear_angle_left_deg, r.shear_angle_right_deg})
      if (std::isfinite(a)) CHECK((a > 0 && a <= 90));
    (r.slot_width_m == 0.05 ? wide : narrow)[{r.friction_pp, r.rolling_friction}] = &r;
  }
  REQUIRE(wide.size() == 4);
  REQUIRE(narrow.size() == 4);
  for (const auto& [k, w] : wide) {
    INFO("mu_pp " << k.mu_pp << " mu_r " << k.mu_r);
    CHECK(w->mass_loss_kg > 0);
    CHECK_FALSE(w->arching);
    CHECK(w->mass_loss_kg >= narrow.at(k)->mass_loss_kg);
  }
  // Rolling friction holds the heap up: at the wide opening and mu_pp = 0.3, AOR(mu_r = 0.5) > AOR(mu_r = 0.1)
  // (24.5 vs 6.7 deg when written); and the roughest corner stands steeper than the smoothest (15.5 vs 6.7 deg).
  auto aor = [&](double mu_pp, double mu_r) {
    const RunRecord& r = *wide.at({mu_pp, mu_r});
    return mean_of_sides(r.aor_left_deg, r.aor_right_deg);
  };
  CHECK(aor(0.3, 0.5) > aor(0.3, 0.1));
  CHECK(aor(0.7, 0.5) > aor(0.3, 0.1));
}
