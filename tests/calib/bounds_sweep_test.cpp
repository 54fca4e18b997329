// dem-sweep bounds (bounds_sweep.hpp) against the fake solver with a CED-dependent mass loss, and the angles bridge
// on a synthetic heap with known angles (dem-angles synth-heap).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "calib/errors.hpp"
#include "calib/sweep/bounds_sweep.hpp"
#include "calib/table/angles_bridge.hpp"
#include "tests/calib/test_files.hpp"

using namespace dd::calib;
namespace fs = std::filesystem;

namespace {

fs::path fresh(const std::string& name) { return test::fresh_dir("sweeps", name); }
using test::write;

size_t lines(const fs::path& p) {
  std::ifstream in(p);
  size_t n = 0;
  for (std::string l; std::getline(in, l);) ++n;
  return n;
}

/// Fake solver: mass = 10 s/0.15 (1.5 - mu_pp - 0.5 mu_r) (1 - CED/S), flows iff mass >= 1 kg, so the CED at which
/// a corner starts to arch is S (1 - 1 / (10 s/0.15 (1.5 - mu_pp - 0.5 mu_r))).
double arching_ced(double s, double mu_pp, double mu_r, double scale) {
  return scale * (1 - 1 / (10 * s / 0.15 * (1.5 - mu_pp - 0.5 * mu_r)));
}

constexpr double kScale = 1e6;  ///< FAKE_DEM_CED_SCALE, J/m^3

std::string bounds_design(const fs::path& d) {
  write(d / "base.toml", "");
  return write(d / "design.toml", R"(base_case = "base.toml"
openings = [0.12, 0.15]
[[axis]]
key = "contact.friction_pp"
values = [0.3, 0.45, 0.6]
[[axis]]
key = "contact.rolling_friction"
values = [0.2, 0.4]
[[axis]]
key = "contact.ced_j_m3"
values = [0]
[[axis]]
key = "walls.aed_j_m3"
same_as = "contact.ced_j_m3"
)");
}

}  // namespace

TEST_CASE("bounds: bisection over real solver runs finds the analytic CED limits and resumes", "[sweep][bounds]") {
  const fs::path d = fresh("bounds");
  setenv("FAKE_DEM_CED_SCALE", "1000000", 1);
  setenv("FAKE_DEM_LOG", (d / "calls.log").string().c_str(), 1);
  BoundsOptions o;
  o.dir = (d / "b").string();
  o.ced_min_j_m3 = 1e4;
  o.ced_max_j_m3 = 1e7;
  o.rel_tol = 0.01;
  o.run.solver = FAKE_DEM_RUN;
  o.run.progress = false;
  const Design des = read_design(bounds_design(d));
  const BoundsResult r = run_ced_bounds(des, o);
  // Lower: the highest-friction corner at the narrowest wide opening arches first.
  const double lower = arching_ced(0.12, 0.6, 0.4, kScale);
  // Upper: the lowest-friction corner must arch at both openings; the widest holds out longest.
  const double upper = arching_ced(0.15, 0.3, 0.2, kScale);
  CHECK(r.field.x0 == 0.3);
  CHECK(r.field.x1 == 0.6);
  CHECK(r.field.y1 == 0.4);
  CHECK(r.bounds.lower_j_m3 <= lower);
  CHECK(r.bounds.lower_j_m3 * 1.01 >= lower);
  CHECK(r.bounds.upper_j_m3 >= upper);
  CHECK(r.bounds.upper_j_m3 <= upper * 1.01);
  CHECK(r.solver_runs > 0);
  CHECK(r.solver_runs <= r.bounds.evaluations);
  const size_t calls = lines(d / "calls.log");
  CHECK(calls == static_cast<size_t>(r.solver_runs));
  CHECK(lines(d / "b" / "bounds.csv") == static_cast<size_t>(r.bounds.evaluations) + 1);
  // A repeated search reuses every run file: no new solver call, same answer.
  const BoundsResult again = run_ced_bounds(des, o);
  CHECK(again.solver_runs == 0);
  CHECK(lines(d / "calls.log") == calls);
  CHECK(again.bounds.lower_j_m3 == r.bounds.lower_j_m3);
  CHECK(again.bounds.upper_j_m3 == r.bounds.upper_j_m3);
  // The AED axis tied to CED reached the solver: run files are named by ids that include walls.aed_j_m3.
  std::ifstream log(d / "b" / "bounds.csv");
  std::string header;
  std::getline(log, header);
  CHECK(header.rfind("run_id,friction_pp,rolling_friction,ced_j_m3,slot_width_m", 0) == 0);
  unsetenv("FAKE_DEM_LOG");
  unsetenv("FAKE_DEM_CED_SCALE");
}

TEST_CASE("bounds: a bracket that does not hold is an input error, the CLI prints both limits", "[sweep][bounds]") {
  const fs::path d = fresh("bounds_cli");
  setenv("FAKE_DEM_CED_SCALE", "1000000", 1);
  BoundsOptions o;
  o.dir = (d / "b").string();
  o.run.solver = FAKE_DEM_RUN;
  o.run.progress = false;
  o.ced_max_j_m3 = 5e5;  // the lowest corner still flows there
  CHECK_THROWS_AS(run_ced_bounds(read_design(bounds_design(d)), o), InputError);
  const std::string base = std::string("'") + DEM_SWEEP + "' bounds " + (d / "design.toml").string() + " --out " +
                           (d / "c").string() + " --solver '" + FAKE_DEM_RUN + "' --wide 0.15 --rel-tol 0.02";
  CHECK(std::system((base + " > " + (d / "out.txt").string()).c_str()) == 0);
  std::ifstream in(d / "out.txt");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CHECK(text.find("lower_ced_j_m3 = ") != std::string::npos);
  CHECK(text.find("upper_ced_j_m3 = ") != std::string::npos);
  const double lower = std::stod(text.substr(text.find("lower_ced_j_m3 = ") + 17));
  CHECK(lower <= arching_ced(0.15, 0.6, 0.4, kScale));
  CHECK(lower * 1.02 >= arching_ced(0.15, 0.6, 0.4, kScale));
  const int bad = std::system((base + " --ced-max 5e5 2>/dev/null >/dev/null").c_str());
  CHECK(WEXITSTATUS(bad) == 2);
  write(d / "flat.toml", "base_case = \"base.toml\"\nopenings = [0.15]\n[[axis]]\nkey = \"contact.friction_pp\"\nvalues = [0.3]\n");
  const int flat = std::system((std::string("'") + DEM_SWEEP + "' bounds " + (d / "flat.toml").string() + " --out " +
                                (d / "f").string() + " --solver '" + FAKE_DEM_RUN + "' 2>/dev/null").c_str());
  CHECK(WEXITSTATUS(flat) == 2);
  unsetenv("FAKE_DEM_CED_SCALE");
}

TEST_CASE("angles bridge: the final snapshot of a synthetic heap gives its angles", "[sweep][angles]") {
  const fs::path d = fresh("angles");
  const std::string h5 = (d / "heap.h5").string();
  const std::string cmd = std::string("'") + DEM_ANGLES + "' synth-heap --shear 77.5,83 --aor 35.1,40.35 --out " + h5 +
                          " > /dev/null";
  REQUIRE(std::system(cmd.c_str()) == 0);
  const AngleResult a = measure_angles(h5);
  CHECK(a.shear_angle_left_deg == Approx(77.5).margin(1.0));
  CHECK(a.shear_angle_right_deg == Approx(83.0).margin(1.0));
  CHECK(a.aor_left_deg == Approx(35.1).margin(1.0));
  CHECK(a.aor_right_deg == Approx(40.35).margin(1.0));
  CHECK(a.flags.empty());
  CHECK_THROWS_AS(measure_angles((d / "missing.h5").string()), RunError);
}
