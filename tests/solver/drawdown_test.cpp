// The scaled-down draw-down case end to end through dem-run: flow at CED = 0, arching at high CED in the narrow
// slot, particles never lost or duplicated and mass conserved, identical results for the same seed and thread
// count, and a killed run resumed from its checkpoint ending exactly like an uninterrupted one.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <sys/wait.h>

#include "solver/case/case_file.hpp"
#include "solver/core/errors.hpp"
#include "solver/io/h5.hpp"
#include "solver/run/drawdown_run.hpp"

using namespace dd;
namespace fs = std::filesystem;

namespace {

// In the build tree, one folder per test case: CTest runs the cases of this file side by side, and two clones
// on one machine must not share a folder either.
const fs::path kDir = fs::path(DD_BINARY_DIR) / "tests" / "solver" / "drawdown";
const fs::path kGuardDir = fs::path(DD_BINARY_DIR) / "tests" / "solver" / "drawdown_guard";
const std::string kCase = std::string(DD_SOURCE_DIR) + "/data/cases/small.toml";
// Shorter flow than the bundled case keeps the suite fast; the flaps open after settling as usual.
const std::string kCommon = " --threads 2 --quiet --set time.flow_time_s=0.5 --set output.checkpoint_interval_s=0.15";

int dem_run(const std::string& args, const fs::path& dir = kDir) {
  const int status = std::system((std::string(DEM_RUN_EXE) + " " + kCase + kCommon + " " + args + " > " +
                                  (dir / "log.txt").string() + " 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : (WIFSIGNALED(status) ? 128 + WTERMSIG(status) : -1);
}

struct RunData {
  std::string flow_state;
  double mass_initial = 0, mass_loss = 0;
  std::vector<double> t, upper, lower, force;
  std::vector<std::vector<std::int64_t>> ids;
  std::vector<std::vector<Vec3>> x, w;
  double total_mass = 0;
  double t_open = 0;
  double wall_time = 0, loop_time = 0;
};

RunData read_run(const std::string& path) {
  auto f = h5::open_file(path);
  RunData d;
  auto s = h5::open_group(f, "summary");
  d.flow_state = h5::read_attr_string(s, "flow_state");
  d.mass_initial = h5::read_attr_double(s, "mass_initial_kg");
  d.mass_loss = h5::read_attr_double(s, "mass_loss_kg");
  d.t_open = h5::read_attr_double(h5::open_group(f, "metadata"), "flap_open_time_s");
  d.wall_time = h5::read_attr_double(h5::open_group(f, "metadata"), "wall_time_s");
  d.loop_time = h5::read_attr_double(h5::open_group(f, "metadata"), "loop_time_s");
  auto lc = h5::open_group(f, "loadcell");
  d.t = h5::read_doubles(lc, "time_s");
  d.upper = h5::read_doubles(lc, "mass_upper_kg");
  d.lower = h5::read_doubles(lc, "mass_lower_kg");
  d.force = h5::read_doubles(lc, "force_upper_n");
  auto sg = h5::open_group(f, "snapshots");
  for (int k = 0; h5::exists(sg, "s00" + std::to_string(k)); ++k) {
    auto g = h5::open_group(sg, "s00" + std::to_string(k));
    d.ids.push_back(h5::read_ints(g, "id"));
    d.x.push_back(h5::read_vec3(g, "position_m"));
    d.w.push_back(h5::read_vec3(g, "angular_velocity_rad_s"));
  }
  return d;
}

void require_identical(const RunData& a, const RunData& b) {
  REQUIRE(a.t == b.t);
  CHECK(a.upper == b.upper);
  CHECK(a.force == b.force);
  REQUIRE(a.x.size() == b.x.size());
  for (std::size_t k = 0; k < a.x.size(); ++k) {
    CHECK(a.ids[k] == b.ids[k]);
    CHECK(a.x[k] == b.x[k]);
    CHECK(a.w[k] == b.w[k]);
  }
}

const std::string kPack = (kDir / "pack.h5").string();

/// The reference run, made once for all sections (Catch re-enters the test case for each).
const RunData& baseline() {
  static const RunData data = [] {
    fs::remove_all(kDir);
    fs::create_directories(kDir);
    const std::string a = (kDir / "a.h5").string();
    REQUIRE(dem_run("--out " + a + " --save-packing " + kPack) == kExitOk);
    return read_run(a);
  }();
  return data;
}

}  // namespace

TEST_CASE("scaled-down draw-down through dem-run", "[drawdown][slow]") {
  const RunData& ra = baseline();
  const std::string b = (kDir / "b.h5").string(), c = (kDir / "c.h5").string();
  const std::string& pack = kPack;

  SECTION("flow at CED = 0 through the wide slot") {
    CHECK(ra.flow_state == "flow");
    CHECK(ra.mass_loss > 0.3 * ra.mass_initial);
  }

  SECTION("no particle lost or duplicated; mass conserved") {
    REQUIRE(ra.ids.size() >= 3);  // settled, t=0.2, t=0.4, end
    const std::size_t n = ra.ids.front().size();
    REQUIRE(n > 1000);
    for (const auto& ids : ra.ids) {
      std::set<std::int64_t> unique(ids.begin(), ids.end());
      CHECK(ids.size() == n);
      CHECK(unique.size() == n);
      CHECK(*unique.begin() == 0);
      CHECK(*unique.rbegin() == static_cast<std::int64_t>(n) - 1);
    }
    const double total = ra.upper.front() + ra.lower.front();
    for (std::size_t k = 0; k < ra.t.size(); ++k) CHECK(ra.upper[k] + ra.lower[k] == Approx(total).epsilon(1e-12));
    CHECK(ra.mass_initial == Approx(total).epsilon(1e-12));
  }

  SECTION("load cells feel the weight of the settled bed") {
    // Over the last 50 ms before opening (bed settled) the mean vertical force on the upper box equals the
    // weight of its content within 2 %.
    double force = 0, mass = 0;
    int n = 0;
    for (std::size_t k = 0; k < ra.t.size(); ++k) {
      if (ra.t[k] < ra.t_open - 0.05 || ra.t[k] >= ra.t_open) continue;
      force += ra.force[k];
      mass += ra.upper[k];
      ++n;
    }
    REQUIRE(n >= 5);
    CHECK(force / 9.81 == Approx(mass).epsilon(0.02));
  }

  SECTION("the time-stepping loop time is recorded, within the whole run's") {
    CHECK(ra.loop_time > 0);
    CHECK(ra.loop_time <= ra.wall_time);
  }

  SECTION("same seed and threads: identical") {
    REQUIRE(dem_run("--out " + b) == kExitOk);
    require_identical(ra, read_run(b));
  }

  SECTION("a killed run resumed from its checkpoint ends identically") {
    // Halt (like kill -9) mid-flow, after the checkpoint at 0.45 s and before the end.
    CHECK(dem_run("--out " + c + " --halt-after-steps 36000") == 137);
    CHECK(!fs::exists(c));
    REQUIRE(fs::exists(c + ".ckpt"));
    REQUIRE(dem_run("--out " + c + " --resume") == kExitOk);
    CHECK(!fs::exists(c + ".ckpt"));
    require_identical(ra, read_run(c));
  }

  SECTION("arching at high CED in the narrow slot, from the saved packing") {
    REQUIRE(dem_run("--out " + c + " --set apparatus.slot_width_m=0.03 --set contact.ced_j_m3=7e5 --set fill.packing_file=\\\"" +
                    pack + "\\\"") == kExitOk);
    const RunData rc = read_run(c);
    CHECK(rc.flow_state == "arching");
    CHECK(rc.mass_loss < 0.1 * rc.mass_initial);
  }
}

TEST_CASE("run-time guard: an overlap above the limit stops the run with the physics exit code", "[drawdown]") {
  fs::create_directories(kGuardDir);
  const std::string out = (kGuardDir / "guard.h5").string();
  CHECK(dem_run("--out " + out + " --set guards.max_overlap_fraction=0.001", kGuardDir) == kExitPhysicsError);
  auto f = h5::open_file(out);
  auto s = h5::open_group(f, "summary");
  CHECK(h5::read_attr_string(s, "status") == "unstable");
  CHECK_THAT(h5::read_attr_string(s, "message"), Catch::Contains("guards.max_overlap_fraction"));
}

TEST_CASE("a settling threshold of 0 opens a saved packing at settle_max_time_s, a positive one at once",
          "[drawdown]") {
  // A saved packing starts at rest, so any positive threshold holds at the first check: the speed comparison
  // with LIGGGHTS (whose deck opens at a fixed time) needs 0 to run the closed phase in both solvers.
  const fs::path dir = fs::path(DD_BINARY_DIR) / "tests" / "solver" / "drawdown_packing";
  fs::create_directories(dir);
  const std::string packing = (dir / "packing.h5").string();
  RunOptions save;
  save.save_packing_path = packing;
  run_drawdown(
      load_case(kCase, {"fill.settle_min_time_s=0", "fill.settle_max_time_s=0.002", "time.flow_time_s=0.0005"}), save);
  const double settle_max_s = 0.003, flow_s = 0.0005;
  auto run_from_packing = [&](const std::string& threshold) {
    return run_drawdown(load_case(kCase, {"fill.packing_file=\"" + packing + "\"",
                                          "fill.settle_ke_per_mass_j_kg=" + threshold, "fill.settle_min_time_s=0",
                                          "fill.settle_max_time_s=0.003", "time.flow_time_s=0.0005",
                                          "guards.check_interval_steps=1"}),
                        {});
  };
  const RunResult fixed = run_from_packing("0");
  CHECK_FALSE(fixed.settled);
  CHECK(fixed.flap_open_time_s >= settle_max_s);
  CHECK(fixed.flap_open_time_s < settle_max_s + 1.5 * fixed.dt_s);
  CHECK(fixed.steps >= std::llround((settle_max_s + flow_s) / fixed.dt_s));
  const RunResult calm = run_from_packing("1e-12");
  CHECK(calm.settled);
  CHECK(calm.flap_open_time_s == 0.0);
  CHECK(calm.steps < std::llround((settle_max_s + flow_s) / calm.dt_s) / 2);
}
