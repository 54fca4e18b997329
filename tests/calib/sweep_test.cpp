// dem-sweep plan / run / resume / collect / emit-slurm against the fake solver (fake_dem_run.cpp).
#include <hdf5.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "calib/errors.hpp"
#include "calib/sweep/collect.hpp"
#include "calib/sweep/design.hpp"
#include "calib/sweep/manifest.hpp"
#include "calib/sweep/runner.hpp"
#include "calib/sweep/sampling.hpp"
#include "calib/sweep/slurm.hpp"
#include "tests/calib/test_files.hpp"

using namespace dd::calib;
namespace fs = std::filesystem;

namespace {

fs::path fresh(const std::string& name) { return test::fresh_dir("sweeps", name); }
using test::write;

/// 2 openings x 3 mu_pp x 2 mu_r = 12 runs; AED tied to CED.
std::string grid_design(const fs::path& dir) {
  write(dir / "base.toml", "[contact]\nfriction_pp = 0.5\n");
  return write(dir / "design.toml", R"(base_case = "base.toml"
openings = [0.12, 0.15]
[[axis]]
key = "contact.friction_pp"
values = [0.3, 0.6, 0.9]
[[axis]]
key = "contact.rolling_friction"
values = [0.4, 0.9]
[[axis]]
key = "cohesion.ced_j_m3"
values = [700000]
[[axis]]
key = "cohesion.aed_j_m3"
same_as = "cohesion.ced_j_m3"
)");
}

std::map<std::string, int> calls_per_file(const fs::path& log) {
  std::map<std::string, int> n;
  std::ifstream in(log);
  std::string line;
  while (std::getline(in, line)) ++n[line];
  return n;
}

RunOptions fake_options() {
  RunOptions o;
  o.solver = FAKE_DEM_RUN;
  o.progress = false;
  return o;
}

struct EnvGuard {
  std::vector<std::string> names;
  void set(const std::string& n, const std::string& v) {
    setenv(n.c_str(), v.c_str(), 1);
    names.push_back(n);
  }
  ~EnvGuard() {
    for (const auto& n : names) unsetenv(n.c_str());
  }
};

}  // namespace

TEST_CASE("FNV-1a 64 matches the reference vectors", "[sweep][plan]") {
  CHECK(fnv1a64("") == 0xcbf29ce484222325ull);
  CHECK(fnv1a64("a") == 0xaf63dc4c8601ec8cull);
  CHECK(run_id_of({{"b", "2"}, {"a", "1"}}) == run_id_of({{"a", "1"}, {"b", "2"}}));
}

TEST_CASE("plan: grid product, unique and stable ids, tied axis", "[sweep][plan]") {
  const fs::path d = fresh("plan");
  const Design des = read_design(grid_design(d));
  const Manifest m = plan(des, (d / "s").string());
  REQUIRE(m.rows.size() == 12);
  std::set<std::string> ids;
  for (const auto& r : m.rows) {
    ids.insert(r.run_id);
    CHECK(r.run_id.size() == 16);
    CHECK(r.set.at("cohesion.aed_j_m3") == r.set.at("cohesion.ced_j_m3"));
    CHECK(r.run_id == run_id_of(r.set));
  }
  CHECK(ids.size() == 12);
  const Manifest again = read_manifest((d / "s").string());
  REQUIRE(again.rows.size() == 12);
  for (size_t i = 0; i < 12; ++i) {
    CHECK(again.rows[i].run_id == m.rows[i].run_id);
    CHECK(again.rows[i].set == m.rows[i].set);
  }
  // Re-planning gives the same ids in the same order.
  const Manifest replanned = plan(read_design((d / "design.toml").string()), (d / "s2").string());
  for (size_t i = 0; i < 12; ++i) CHECK(replanned.rows[i].run_id == m.rows[i].run_id);
  CHECK(m.rows[0].set.at("apparatus.slot_width_m") == "0.12");
}

TEST_CASE("plan: LHS and Sobol give the requested counts per opening", "[sweep][plan]") {
  const fs::path d = fresh("sampled");
  write(d / "base.toml", "");
  for (const std::string method : {"lhs", "sobol"}) {
    const std::string p = write(d / (method + ".toml"), "base_case = \"base.toml\"\nseed = 3\nopenings = [0.09, 0.12, 0.15]\n"
                                "[sampling]\nmethod = \"" + method + "\"\ncount = 16\n"
                                "[[axis]]\nkey = \"contact.friction_pp\"\nrange = [0.3, 1.1]\n"
                                "[[axis]]\nkey = \"cohesion.ced_j_m3\"\nrange = [1e5, 1e6]\nlog = true\n");
    const auto runs = expand(read_design(p));
    CHECK(runs.size() == 48);
    for (const auto& r : runs) {
      const double c = std::stod(r.set.at("cohesion.ced_j_m3"));
      CHECK(c >= 1e5);
      CHECK(c <= 1e6);
    }
  }
}

TEST_CASE("LHS and Sobol points are stratified in every dimension", "[sweep][sampling]") {
  for (const auto& pts : {latin_hypercube(16, 4, 9), sobol(16, 6, 0), sobol(16, 6, 5)}) {
    for (size_t k = 0; k < pts[0].size(); ++k) {
      std::set<int> strata;
      for (const auto& p : pts) strata.insert(int(p[k] * 16));
      CHECK(strata.size() == 16);
    }
  }
  CHECK(sobol(4, 2, 0)[1][0] == 0.5);
  CHECK(sobol(4, 2, 0)[2][1] == 0.25);  // second dimension: 0, 0.5, 0.25, 0.75
  CHECK_THROWS_AS(sobol(4, kSobolMaxDim + 1, 0), InputError);
}

TEST_CASE("bad design files are rejected with the key named", "[sweep][plan]") {
  const fs::path d = fresh("bad");
  const std::string p = write(d / "d.toml", "base_case = \"b.toml\"\n[[axis]]\nkey = \"contact.friction_pp\"\n");
  try {
    read_design(p);
    FAIL("no exception");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("contact.friction_pp") != std::string::npos);
  }
  const std::string cmd = std::string("'") + DEM_SWEEP + "' plan " + p + " --out " + (d / "s").string() + " 2>/dev/null";
  const int rc = std::system(cmd.c_str());
  CHECK(WEXITSTATUS(rc) == 2);
}

TEST_CASE("resume: an interrupted sweep runs each remaining row exactly once", "[sweep][run]") {
  const fs::path d = fresh("resume");
  const Manifest m = plan(read_design(grid_design(d)), (d / "s").string());
  EnvGuard env;
  env.set("FAKE_DEM_LOG", (d / "calls.log").string());
  env.set("FAKE_DEM_ABORT_ON_CALL", "3");
  RunOptions o = fake_options();
  o.max_runs = 5;
  const SweepSummary first = run_sweep(m, o);
  CHECK(first.ok == 4);
  CHECK(first.failed == 1);  // the aborted third call
  CHECK(first.remaining == 7);
  // A stale partial file of a row not yet run must be removed before that row runs.
  const std::string stale = run_file(m.dir, m.rows[11].run_id) + ".part";
  write(stale, "partial");
  o.max_runs = -1;
  o.procs = 2;
  const SweepSummary second = run_sweep(m, o);
  CHECK(second.skipped == 4);
  CHECK(second.ok == 8);
  CHECK(second.failed == 0);
  CHECK_FALSE(fs::exists(stale));
  const auto calls = calls_per_file(d / "calls.log");
  CHECK(calls.size() == 12);
  int twice = 0;
  for (const auto& [file, n] : calls) {
    CHECK(n <= 2);
    twice += n == 2;
  }
  CHECK(twice == 1);  // only the aborted row ran again
  for (const auto& r : m.rows) CHECK(fs::exists(run_file(m.dir, r.run_id)));
  // A third run has nothing to do.
  const SweepSummary third = run_sweep(m, o);
  CHECK(third.skipped == 12);
  CHECK(calls_per_file(d / "calls.log").size() == 12);
}

TEST_CASE("collect keeps unstable and failed rows with their status", "[sweep][collect]") {
  const fs::path d = fresh("collect");
  const Manifest m = plan(read_design(grid_design(d)), (d / "s").string());
  EnvGuard env;
  env.set("FAKE_DEM_UNSTABLE_MU_PP", "0.85");  // mu_pp = 0.9: unstable (exit 3, run file written)
  env.set("FAKE_DEM_FAIL_MU_R", "0.85");       // mu_r = 0.9: failed (exit 1, no file)
  run_sweep(m, fake_options());
  const auto rows = collect_to_csv(m);
  REQUIRE(rows.size() == 12);
  const auto back = read_results_csv((d / "s" / "results.csv").string());
  REQUIRE(back.size() == 12);
  int ok = 0, unstable = 0, failed = 0;
  for (const auto& r : back) {
    if (r.status == RunStatus::ok) {
      ++ok;
      CHECK(r.mass_loss_kg == Approx(10 * r.slot_width_m / 0.15 * (1.5 - r.friction_pp - 0.5 * r.rolling_friction)));
      CHECK(r.ced_j_m3 == 7e5);
      CHECK(r.aed_j_m3 == 7e5);
      CHECK(r.arching == (r.mass_loss_kg < 1));
      CHECK(std::isnan(r.aor_left_deg));  // the fake's run files have no snapshot: NaN angles, reason in the message
      CHECK(r.message.find("angles: ") != std::string::npos);
    } else if (r.status == RunStatus::unstable) {
      ++unstable;
      CHECK(r.friction_pp == 0.9);
      CHECK(r.message == "overlap guard tripped");
    } else {
      ++failed;
      CHECK(r.rolling_friction == 0.9);
      CHECK(r.message.find("exit code 1") != std::string::npos);
    }
  }
  CHECK(ok == 4);        // mu_pp in {0.3, 0.6}, mu_r = 0.4, 2 openings
  // results.h5: one dataset per column, same rows and order as the CSV.
  const hid_t f = H5Fopen((d / "s" / "results.h5").string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  for (const auto& c : results_columns()) CHECK(H5Lexists(f, c.c_str(), H5P_DEFAULT) > 0);
  const hid_t ds = H5Dopen2(f, "mass_loss_kg", H5P_DEFAULT);
  std::vector<double> mass(12, -1);
  const hid_t sp = H5Dget_space(ds);
  CHECK(H5Sget_simple_extent_npoints(sp) == 12);
  H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, mass.data());
  for (size_t i = 0; i < 12; ++i) CHECK((std::isnan(mass[i]) ? std::isnan(back[i].mass_loss_kg) : mass[i] == Approx(back[i].mass_loss_kg)));
  H5Sclose(sp);
  H5Dclose(ds);
  const hid_t st = H5Dopen2(f, "status", H5P_DEFAULT);
  std::vector<char*> status(12, nullptr);
  const hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, H5T_VARIABLE);
  H5Tset_cset(t, H5T_CSET_UTF8);
  REQUIRE(H5Dread(st, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, status.data()) >= 0);
  for (size_t i = 0; i < 12; ++i) CHECK(std::string(status[i]) == to_string(back[i].status));
  for (char* p : status) H5free_memory(p);
  H5Tclose(t);
  H5Dclose(st);
  H5Fclose(f);
  CHECK(unstable == 2);  // mu_pp = 0.9, mu_r = 0.4
  CHECK(failed == 6);    // mu_r = 0.9
}

TEST_CASE("emit-slurm writes an array script over all rows", "[sweep][slurm]") {
  const fs::path d = fresh("slurm");
  const Manifest m = plan(read_design(grid_design(d)), (d / "s").string());
  SlurmOptions so;
  so.sweep_exe = DEM_SWEEP;
  so.solver = FAKE_DEM_RUN;
  so.threads = 4;
  so.max_parallel = 3;
  std::ifstream in(emit_slurm(m, so));
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string s = ss.str();
  CHECK(s.find("#SBATCH --array=0-11%3\n") != std::string::npos);
  CHECK(s.find("#SBATCH --cpus-per-task=4\n") != std::string::npos);
  CHECK(s.find("run-one") != std::string::npos);
  CHECK(s.find("--index \"$SLURM_ARRAY_TASK_ID\"") != std::string::npos);
  // The task command works as written: run row 5 through the real dem-sweep binary.
  const std::string cmd = std::string("SLURM_ARRAY_TASK_ID=5 bash ") + (d / "s" / "sweep.sbatch").string();
  CHECK(std::system(cmd.c_str()) == 0);
  CHECK(fs::exists(run_file(m.dir, m.rows[5].run_id)));
  CHECK_FALSE(fs::exists(run_file(m.dir, m.rows[4].run_id)));
}
