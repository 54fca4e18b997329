// dem-calibrate plan / run / status / report on the fake solver (FAKE_DEM_MODEL=calib: four parameters with AED !=
// CED, seed noise, a load-cell flow rate), and resuming after a solver crash and after SIGKILL of the calibrator:
// no finished run is run again and the result is the uninterrupted one.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "calib/calibrate/calibration.hpp"
#include "calib/table/measurements.hpp"
#include "tests/calib/test_files.hpp"

using namespace dd::calib;
namespace fs = std::filesystem;

namespace {

// Truth mu_pp 0.62, mu_r 0.37, CED 4.5e5, AED 1.4e5 through the fake's formulas (fake_dem_run.cpp), rounded.
const char* kMeasurements = R"(# fake truth: mu_pp 0.62, mu_r 0.37, CED 4.5e5 J/m3, AED 1.4e5 J/m3
[band]
rel_tol = 0.10
[[opening]]
slot_width_m = 0.09
arched = true
mass_loss_kg = { mean = 0.57, use = false }
[[opening]]
slot_width_m = 0.12
mass_loss_kg = { mean = 1.96 }
flow_rate_kg_s = { mean = 10.22 }
[[opening]]
slot_width_m = 0.15
mass_loss_kg = { mean = 3.35 }
flow_rate_kg_s = { mean = 14.84 }
)";

const char* kCalibration = R"(base_case = "base.toml"
measurements = "meas.toml"
seed = 3
[[parameter]]
key = "contact.friction_pp"
range = [0.3, 1.0]
[[parameter]]
key = "contact.rolling_friction"
range = [0.1, 0.8]
[[parameter]]
key = "contact.ced_j_m3"
range = [0, 6e5]
[[parameter]]
key = "walls.aed_j_m3"
range = [2e4, 6e5]
log = true
[waves]
first_points = 12
points = 6
max = 3
[replicates]
points = 1
seeds = [101, 102]
[stop]
runs = 120
[emulator]
restarts = 3
[sampling]
candidates = 4000
max_batches = 4
posterior_samples = 400
[report]
raster = 60
[[check]]
name = "truth"
[check.set]
"contact.friction_pp" = 0.62
"contact.rolling_friction" = 0.37
"contact.ced_j_m3" = 4.5e5
"walls.aed_j_m3" = 1.4e5
)";

struct Env {
  std::vector<std::string> names;
  void set(const std::string& n, const std::string& v) {
    setenv(n.c_str(), v.c_str(), 1);
    names.push_back(n);
  }
  ~Env() {
    for (const auto& n : names) unsetenv(n.c_str());
  }
};

/// A planned calibration folder `name`/cal with the fake model's environment; returns the folder.
fs::path planned(const std::string& name, Env& env) {
  const fs::path d = test::fresh_dir("calibrate_loop", name);
  test::write(d / "base.toml", "[contact]\nfriction_pp = 0.5\n");
  test::write(d / "meas.toml", kMeasurements);
  test::write(d / "cal.toml", kCalibration);
  env.set("FAKE_DEM_MODEL", "calib");
  env.set("FAKE_DEM_NOISE", "0.01");
  env.set("FAKE_DEM_LOG", (d / "calls.log").string());
  // --no-check: the fake solver has no --check (the real dem-run next to dem-calibrate would refuse base.toml).
  const std::string cmd = std::string(DEM_CALIBRATE) + " plan " + (d / "cal.toml").string() + " --out " +
                          (d / "cal").string() + " --no-check > " + (d / "plan.out").string() + " 2>&1";
  REQUIRE(WEXITSTATUS(std::system(cmd.c_str())) == 0);
  return d;
}

int calibrate(const fs::path& d, const std::string& verb_args, const std::string& log_name) {
  const std::string cmd = std::string(DEM_CALIBRATE) + " " + verb_args + " > " + (d / log_name).string() + " 2>&1";
  return WEXITSTATUS(std::system(cmd.c_str()));
}

std::string run_args(const fs::path& d) {
  return "run " + (d / "cal").string() + " --solver " + FAKE_DEM_RUN + " -P 2 --quiet";
}

std::map<std::string, int> calls(const fs::path& log) {
  std::map<std::string, int> n;
  std::ifstream in(log);
  for (std::string line; std::getline(in, line);) ++n[line];
  return n;
}

std::string text(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

int repeated(const std::map<std::string, int>& n) {
  int r = 0;
  for (const auto& kv : n) r += kv.second - 1;
  return r;
}

}  // namespace

TEST_CASE("dem-calibrate: plan, run, status and report on the fake solver find the truth", "[calibrate][loop]") {
  Env env;
  const fs::path d = planned("full", env);
  env.set("FAKE_DEM_UNSTABLE_MU_PP", "0.95");  // a corner of the field goes unstable: masked and reported
  REQUIRE(calibrate(d, run_args(d), "run.out") == 0);
  const std::string out = text(d / "run.out");
  CHECK_THAT(out, Catch::Contains("wave 1: 42 runs") && Catch::Contains("stopped after wave"));
  CHECK(fs::exists(d / "cal" / "result.toml"));
  CHECK(fs::exists(d / "cal" / "wave1" / "results.csv"));
  CHECK(fs::exists(d / "cal" / "confirm" / "results.csv"));
  CHECK(repeated(calls(d / "calls.log")) == 0);  // every run once

  REQUIRE(calibrate(d, "status " + (d / "cal").string(), "status.out") == 0);
  CHECK_THAT(text(d / "status.out"),
             Catch::Contains("wave 1: 42/42 runs have a run file") && Catch::Contains("finished"));

  REQUIRE(calibrate(d, "report " + (d / "cal").string(), "report.out") == 0);
  const fs::path rep = d / "cal" / "report";
  for (const char* f : {"report.md", "report.json", "nroy_wave1.png", "nroy_wave1.svg", "emulators.png"})
    CHECK(fs::exists(rep / f));
  const std::string md = text(rep / "report.md");
  CHECK_THAT(md, Catch::Contains("## Confirmation runs") && Catch::Contains("## Identifiability") &&
                     Catch::Contains("![overlap_ced"));
  CHECK_THAT(md, Catch::Contains("runs were masked") && Catch::Contains("Region that produced them") &&
                     Catch::Contains("overlap guard tripped"));
  // The truth lies inside the final NROY and the credible region.
  const CalibrationState s = analyse_folder((d / "cal").string());
  const CalibrationConfig& c = s.folder.config;
  Eigen::VectorXd truth(4);
  truth << c.params[0].unit(0.62), c.params[1].unit(0.37), c.params[2].unit(4.5e5), c.params[3].unit(1.4e5);
  CHECK(nroy_implausibility(s.sets, truth.transpose(), c)[0] <= c.cutoff);
  CHECK(in_credible_region(s.post, s.sets, truth, c));
  CHECK(s.waves.back().nroy.fraction() < 0.1);
  CHECK(s.post.best_in_nroy);
  CHECK(s.confirm_runs.size() == 3);
  CHECK_THAT(text(rep / "report.json"),
             Catch::Contains("\"name\": \"truth\"") && Catch::Contains("\"in_credible\": true"));
}

TEST_CASE("dem-calibrate: resumes after a solver crash and after SIGKILL, never rerunning a finished run",
          "[calibrate][loop][resume]") {
  Env env;
  const fs::path ref = planned("reference", env);
  REQUIRE(calibrate(ref, run_args(ref), "run.out") == 0);
  const std::string expected = text(ref / "cal" / "result.toml");
  const size_t runs = calls(ref / "calls.log").size();

  // A solver crash (abort on the 50th call, in wave 2): run exits 1 naming the log; the next run resumes.
  Env env2;
  const fs::path crash = planned("crash", env2);
  env2.set("FAKE_DEM_ABORT_ON_CALL", "50");
  CHECK(calibrate(crash, run_args(crash), "run1.out") == 1);
  CHECK_THAT(text(crash / "run1.out"), Catch::Contains("runs failed") && Catch::Contains(".log"));
  unsetenv("FAKE_DEM_ABORT_ON_CALL");
  REQUIRE(calibrate(crash, run_args(crash), "run2.out") == 0);
  const auto crash_calls = calls(crash / "calls.log");
  CHECK(crash_calls.size() == runs);
  CHECK(repeated(crash_calls) == 1);  // only the crashed run, again
  CHECK(text(crash / "cal" / "result.toml") == expected);

  // SIGKILL of the calibrator in the middle of wave 2; the runs in flight (at most -P 2) may be redone.
  Env env3;
  const fs::path kill = planned("kill", env3);
  const std::string args = run_args(kill) + " > " + (kill / "run1.out").string() + " 2>&1";
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);
    execl("/bin/sh", "sh", "-c", ("exec " + std::string(DEM_CALIBRATE) + " " + args).c_str(), (char*)nullptr);
    _exit(127);
  }
  const auto t0 = std::chrono::steady_clock::now();
  while (calls(kill / "calls.log").size() < 50 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ::kill(pid, SIGKILL);
  int st = 0;
  waitpid(pid, &st, 0);
  CHECK(WIFSIGNALED(st));
  CHECK_FALSE(fs::exists(kill / "cal" / "result.toml"));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // orphaned runs, if any, finish
  REQUIRE(calibrate(kill, run_args(kill), "run2.out") == 0);
  const auto kill_calls = calls(kill / "calls.log");
  CHECK(kill_calls.size() == runs);
  CHECK(repeated(kill_calls) <= 2);
  CHECK(text(kill / "cal" / "result.toml") == expected);
}

TEST_CASE("dem-calibrate target: the [truth]'s runs make a synthetic measurement file", "[calibrate][loop]") {
  Env env;
  const fs::path d = planned("target", env);
  test::write(d / "cal.toml",
              std::string(kCalibration) +
                  "[truth]\nset = { \"contact.friction_pp\" = 0.62, \"contact.rolling_friction\" = 0.37, "
                  "\"contact.ced_j_m3\" = 4.5e5, \"walls.aed_j_m3\" = 1.4e5 }\nseeds = [7, 8, 9]\n");
  const std::string args = "target " + (d / "cal.toml").string() + " --out " + (d / "truth").string() + " --solver " +
                           FAKE_DEM_RUN + " --quiet";
  REQUIRE(calibrate(d, args, "target.out") == 0);
  const Measurements m = read_measurements((d / "truth" / "measurements.toml").string());
  REQUIRE(m.openings.size() == 3);
  CHECK(m.openings[0].arched);
  CHECK_FALSE(m.openings[1].arched);
  REQUIRE(m.openings[1].targets.size() == 2);
  const Target& mass = m.openings[1].targets[0];
  CHECK(mass.mean == Approx(1.96).epsilon(0.03));  // the fake's value at the truth, within the 1 % seed noise
  CHECK(mass.reps == 3);
  CHECK(mass.rep_std > 0);
  CHECK(mass.half_width == Approx(0.1 * mass.mean).epsilon(1e-3));
  CHECK(calls(d / "calls.log").size() == 9);
  REQUIRE(calibrate(d, args, "target2.out") == 0);  // again: nothing to run
  CHECK(calls(d / "calls.log").size() == 9);
  CHECK(repeated(calls(d / "calls.log")) == 0);
}

TEST_CASE("dem-calibrate run: a SLURM array per wave, --max-runs, and status in between", "[calibrate][loop]") {
  Env env;
  const fs::path d = planned("slurm", env);
  const std::string dir = (d / "cal").string();
  REQUIRE(calibrate(d, "run " + dir + " --slurm -T 2 --max-parallel 4 --solver " + FAKE_DEM_RUN, "slurm.out") == 0);
  CHECK_THAT(text(d / "slurm.out"), Catch::Contains("pending: 42 runs") && Catch::Contains("sbatch"));
  const std::string script = text(d / "cal" / "wave1" / "sweep.sbatch");
  CHECK_THAT(script, Catch::Contains("--array=0-41%4") && Catch::Contains("run-one") && Catch::Contains("--threads 2"));
  CHECK(calls(d / "calls.log").empty());  // nothing ran here
  REQUIRE(calibrate(d, run_args(d) + " --max-runs 5", "max.out") == 0);
  CHECK_THAT(text(d / "max.out"), Catch::Contains("stopped by --max-runs"));
  CHECK(calls(d / "calls.log").size() == 5);
  REQUIRE(calibrate(d, "status " + dir, "status.out") == 0);
  CHECK_THAT(text(d / "status.out"), Catch::Contains("wave 1: 5/42 runs have a run file") &&
                                         Catch::Contains("next: dem-calibrate run"));
}
