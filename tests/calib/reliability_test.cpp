// Issue 26 in dem-sweep and dem-iso: a full disk publishes nothing (manifest, results table, report, plots), a run
// file that does not open counts as missing, values written into the batch script are checked, a stopped runner
// ends its runs, a locked row is never run twice at once, and bad tables or measurement files are clear errors
// (docs/architecture.md, "Reliability").
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <thread>

#include "calib/errors.hpp"
#include "calib/plot/plot_canvas.hpp"
#include "calib/sweep/collect.hpp"
#include "calib/sweep/design.hpp"
#include "calib/sweep/manifest.hpp"
#include "calib/sweep/runner.hpp"
#include "calib/sweep/slurm.hpp"
#include "calib/table/csv.hpp"
#include "calib/table/measurements.hpp"
#include "calib/table/results_table.hpp"
#include "tests/calib/test_files.hpp"
#include "tests/fault_injection.hpp"

using namespace dd::calib;
namespace fs = std::filesystem;
using dd::test::slurp;

namespace {

fs::path fresh(const std::string& name) { return test::fresh_dir("reliability", name); }

std::string design(const fs::path& dir) {
  test::write(dir / "base.toml", "[contact]\nfriction_pp = 0.5\n");
  return test::write(dir / "design.toml", R"(base_case = "base.toml"
openings = [0.12]
[[axis]]
key = "contact.friction_pp"
values = [0.3, 0.6]
[[axis]]
key = "contact.rolling_friction"
values = [0.4, 0.9]
)");
}

RunOptions fake() {
  RunOptions o;
  o.solver = FAKE_DEM_RUN;
  o.progress = false;
  return o;
}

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

int lines_of(const fs::path& p) {
  std::ifstream in(p);
  int n = 0;
  for (std::string l; std::getline(in, l);) ++n;
  return n;
}

const std::string kResults = std::string(DD_SOURCE_DIR) + "/data/sweeps/small_results.csv";
const std::string kMeasurements = std::string(DD_SOURCE_DIR) + "/data/sweeps/small_measurements.toml";

/// The checked-in results table with `column` set to `value` in every row (or only in row `only`, 0-based).
std::string edited_results(const fs::path& dir, const std::string& column, const std::string& value, int only = -1) {
  CsvTable t = read_csv(kResults);
  const int c = t.column(column);
  for (std::size_t r = 0; r < t.rows.size(); ++r)
    if (only < 0 || static_cast<int>(r) == only) t.rows[r][static_cast<std::size_t>(c)] = value;
  const std::string p = (dir / ("results_" + column + ".csv")).string();
  write_csv(p, t);
  return p;
}

int dem_iso(const std::string& args, const std::string& log, long long limit = -1) {
  const std::string iso = (fs::path(DEM_SWEEP).parent_path() / "dem-iso").string();
  return dd::test::run_shell("'" + iso + "' " + args, log, limit);
}

}  // namespace

TEST_CASE("sweep writers on a full disk: IoError and neither the file nor its temporary", "[reliability][full_disk]") {
  const fs::path d = fresh("writers");
  CsvTable t;
  t.header = {"a", "b"};
  for (int i = 0; i < 200; ++i) t.rows.push_back({std::to_string(i), "x"});
  const Design des = read_design(design(d));
  {
    dd::test::FileSizeLimit full(100);
    CHECK_THROWS_AS(write_csv((d / "t.csv").string(), t), dd::IoError);
    // plan: manifest.csv and design.toml together (a 0-byte manifest used to be left).
    CHECK_THROWS_AS(plan(des, (d / "s").string()), dd::IoError);
  }
  CHECK_FALSE(fs::exists(d / "t.csv"));
  CHECK_FALSE(fs::exists(d / "t.csv.tmp"));
  CHECK_FALSE(fs::exists(d / "s" / "manifest.csv"));
  CHECK_FALSE(fs::exists(d / "s" / "design.toml"));
  CHECK(dd::test::files_under((d / "s").string()).empty());
  write_csv((d / "t.csv").string(), t);
  CHECK(read_csv((d / "t.csv").string()).rows.size() == 200);
}

TEST_CASE("collect on a full disk writes neither results.csv nor results.h5", "[reliability][full_disk][collect]") {
  const fs::path d = fresh("collect_full");
  const Manifest m = plan(read_design(design(d)), (d / "s").string());
  REQUIRE(run_sweep(m, fake()).ok == 4);
  {
    dd::test::FileSizeLimit full(1500);  // the CSV (about 1 kB) fits, the HDF5 table does not
    CHECK_THROWS_AS(collect_to_csv(m), dd::IoError);
  }
  CHECK_FALSE(fs::exists(d / "s" / "results.csv"));
  CHECK_FALSE(fs::exists(d / "s" / "results.h5"));
  CHECK_FALSE(fs::exists(d / "s" / "results.csv.tmp"));
  CHECK_FALSE(fs::exists(d / "s" / "results.h5.part"));
  CHECK(collect_to_csv(m).size() == 4);
  CHECK(fs::exists(d / "s" / "results.csv"));
  CHECK(fs::exists(d / "s" / "results.h5"));
}

TEST_CASE("a run file that does not open counts as missing: run again, and collected as failed",
          "[reliability][run][collect]") {
  const fs::path d = fresh("damaged_run");
  const Manifest m = plan(read_design(design(d)), (d / "s").string());
  Env env;
  env.set("FAKE_DEM_LOG", (d / "calls.log").string());
  REQUIRE(run_sweep(m, fake()).ok == 4);
  const std::string victim = run_file(m.dir, m.rows[2].run_id);
  const std::string bytes = slurp(victim);
  dd::test::write_bytes(victim, bytes.substr(0, bytes.size() / 3));  // what a full disk used to leave
  CHECK_FALSE(run_file_usable(victim));
  CHECK(run_file_usable(run_file(m.dir, m.rows[1].run_id)));
  const auto rows = collect(m);
  CHECK(rows[2].status == RunStatus::failed);
  CHECK(rows[2].message.find(victim) != std::string::npos);
  CHECK(rows[1].status == RunStatus::ok);
  const SweepSummary again = run_sweep(m, fake());
  CHECK(again.skipped == 3);
  CHECK(again.ok == 1);
  CHECK(lines_of(d / "calls.log") == 5);
  CHECK(run_file_usable(victim));
}

TEST_CASE("collect survives a run file on which libhdf5 crashes: the row failed, the table written",
          "[reliability][collect]") {
  const fs::path d = fresh("crasher");
  const Manifest m = plan(read_design(design(d)), (d / "s").string());
  REQUIRE(run_sweep(m, fake()).ok == 4);
  const std::string heap = (d / "heap.h5").string();
  REQUIRE(dd::test::run_shell(std::string("'") + DEM_ANGLES + "' synth-heap --radius-mm 8 --out " + heap,
                              (d / "synth.log").string()) == 0);
  const std::string victim = run_file(m.dir, m.rows[0].run_id);
  dd::test::write_bytes(victim, dd::test::hdf5_crasher(slurp(heap)));
  const auto rows = collect_to_csv(m);  // used to crash inside libhdf5, with no table written
  // What the damage breaks depends on where the flipped bits land: here /summary's status reads as ''. Either way the
  // row names the file and has no angles.
  CHECK(rows[0].status == RunStatus::failed);
  CHECK(rows[0].message.find(victim) != std::string::npos);
  CHECK(std::isnan(rows[0].aor_left_deg));
  CHECK(rows[1].status == RunStatus::ok);
  CHECK(read_results_csv((d / "s" / "results.csv").string()).size() == 4);
}

TEST_CASE("emit-slurm refuses values that would add lines to the batch script", "[reliability][slurm]") {
  const fs::path d = fresh("slurm");
  const Manifest m = plan(read_design(design(d)), (d / "s").string());
  SlurmOptions so;
  so.sweep_exe = DEM_SWEEP;
  so.solver = FAKE_DEM_RUN;
  so.time_limit = "1:00\n#SBATCH --mem=1T";
  CHECK_THROWS_WITH(emit_slurm(m, so), Catch::Contains("--time") && Catch::Contains("control character"));
  so.time_limit = "1:00";
  so.partition = "short; rm -rf /";
  CHECK_THROWS_WITH(emit_slurm(m, so), Catch::Contains("--partition"));
  so.partition = "short";
  so.solver = std::string(FAKE_DEM_RUN) + "\nrm -rf /tmp/x";
  CHECK_THROWS_AS(emit_slurm(m, so), InputError);
  CHECK_FALSE(fs::exists(d / "s" / "sweep.sbatch"));
  // Through the CLI: exit 2 and no script.
  const std::string cmd = std::string("'") + DEM_SWEEP + "' emit-slurm " + (d / "s").string() + " --solver " +
                          FAKE_DEM_RUN + " --time \"$(printf '1:00\\n#SBATCH --mem=1T')\"";
  CHECK(dd::test::run_shell(cmd, (d / "cli.log").string()) == 2);
  CHECK_FALSE(fs::exists(d / "s" / "sweep.sbatch"));
  // Paths are single-quoted, a quote inside one included.
  CHECK(shell_quote("a'b c") == "'a'\\''b c'");
  so.solver = FAKE_DEM_RUN;
  const std::string script = slurp(emit_slurm(m, so));
  CHECK(script.find("#SBATCH --time=1:00\n") != std::string::npos);
  CHECK(script.find("--solver '" + std::string(FAKE_DEM_RUN) + "'") != std::string::npos);
}

TEST_CASE("dem-sweep run stopped by SIGTERM ends its dem-run children", "[reliability][run][signals]") {
  const fs::path d = fresh("stop");
  plan(read_design(design(d)), (d / "s").string());
  const std::string pids = (d / "pids").string();
  const std::string cmd = "export FAKE_DEM_SLEEP_S=60 FAKE_DEM_PIDFILE=" + pids + "; exec '" + DEM_SWEEP + "' run " +
                          (d / "s").string() + " -P 2 --quiet --solver " + FAKE_DEM_RUN;
  const pid_t sweep = fork();
  if (sweep == 0) {
    execl("/bin/sh", "sh", "-c", (cmd + " > " + (d / "sweep.log").string() + " 2>&1").c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  for (int k = 0; k < 200 && lines_of(pids) < 2; ++k) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  REQUIRE(lines_of(pids) == 2);
  kill(sweep, SIGTERM);
  int st = 0;
  waitpid(sweep, &st, 0);
  CHECK(WIFEXITED(st));
  CHECK(WEXITSTATUS(st) == dd::kExitInterrupted);
  CHECK(slurp((d / "sweep.log").string()).find("stopped by signal 15") != std::string::npos);
  std::ifstream in(pids);
  for (pid_t child; in >> child;) CHECK(kill(child, 0) != 0);  // gone (reaped by the runner), not orphaned
  // No run file and no failure marker for the stopped rows: a rerun runs them.
  const Manifest m = read_manifest((d / "s").string());
  for (const auto& r : m.rows) {
    CHECK_FALSE(fs::exists(run_file(m.dir, r.run_id)));
    CHECK_FALSE(fs::exists(fail_file(m.dir, r.run_id)));
  }
}

TEST_CASE("dem-sweep asks dem-run to continue from the checkpoint of a stopped run", "[reliability][run][resume]") {
  // A stopped sweep ends its runs with SIGTERM and dem-run writes <out>.ckpt; the rerun must pass --resume, or the
  // run starts again from t = 0 (dem-run's own --resume is tested in tests/solver).
  const fs::path d = fresh("resume");
  const Manifest m = plan(read_design(design(d)), (d / "s").string());
  Env env;
  env.set("FAKE_DEM_ARGV_LOG", (d / "argv.log").string());
  CHECK(run_row(m, m.rows[0], fake()) == RowOutcome::ok);
  const std::string line = slurp((d / "argv.log").string());
  CHECK(line.find(" --resume") != std::string::npos);
  CHECK(line.find("--out " + run_file(m.dir, m.rows[0].run_id)) != std::string::npos);
}

TEST_CASE("a row whose lock another runner holds is left to it", "[reliability][run][lock]") {
  const fs::path d = fresh("lock");
  const Manifest m = plan(read_design(design(d)), (d / "s").string());
  Env env;
  env.set("FAKE_DEM_LOG", (d / "calls.log").string());
  // Another runner on row 1: its lock file held (as that runner and its dem-run child hold it).
  fs::create_directories(fs::path(m.dir) / "locks");
  const std::string lock = (fs::path(m.dir) / "locks" / (m.rows[1].run_id + ".lock")).string();
  const int fd = open(lock.c_str(), O_RDWR | O_CREAT, 0644);
  REQUIRE(fd >= 0);
  REQUIRE(flock(fd, LOCK_EX | LOCK_NB) == 0);
  const SweepSummary s = run_sweep(m, fake());
  CHECK(s.ok == 3);
  CHECK(s.busy == 1);
  CHECK_FALSE(fs::exists(run_file(m.dir, m.rows[1].run_id)));
  CHECK(run_row(m, m.rows[1], fake()) == RowOutcome::skipped);
  close(fd);  // the other runner is done (without finishing the row): it runs now
  CHECK(run_row(m, m.rows[1], fake()) == RowOutcome::ok);
  CHECK(lines_of(d / "calls.log") == 4);
}

TEST_CASE("measurement files: use = \"false\" (a string) is a type error, not a used target", "[reliability][iso]") {
  const fs::path d = fresh("measurements");
  const std::string bad = test::write(d / "m.toml", "[[opening]]\nslot_width_m = 0.05\nmass_loss_kg = { mean = 0.5, use = \"false\" }\n");
  CHECK_THROWS_WITH(read_measurements(bad), Catch::Contains("use") && Catch::Contains("true or false"));
  const std::string nan = test::write(d / "n.toml", "[[opening]]\nslot_width_m = 0.05\nmass_loss_kg = { mean = nan }\n");
  CHECK_THROWS_WITH(read_measurements(nan), Catch::Contains("finite"));
  const std::string arched = test::write(d / "a.toml", "[[opening]]\nslot_width_m = 0.05\narched = 1\nmass_loss_kg = { mean = 0.5 }\n");
  CHECK_THROWS_WITH(read_measurements(arched), Catch::Contains("arched"));
  CHECK_THROWS_WITH(read_measurements("/dev/zero"), Catch::Contains("not a regular file"));
  const std::string ok = test::write(d / "ok.toml", "[[opening]]\nslot_width_m = 0.05\nmass_loss_kg = { mean = 0.5, use = false }\n");
  CHECK_FALSE(read_measurements(ok).openings[0].targets[0].use);
}

TEST_CASE("dem-iso: an infinite mass loss is refused, a constant observable plots, outputs appear together",
          "[reliability][iso]") {
  const fs::path d = fresh("iso");
  // It segfaulted while plotting, after it had written its report.
  const std::string inf = edited_results(d, "mass_loss_kg", "inf", 3);
  CHECK(dem_iso(inf + " " + kMeasurements + " --out " + (d / "inf").string(), (d / "inf.log").string()) == 2);
  CHECK(slurp((d / "inf.log").string()).find("not a finite number") != std::string::npos);
  CHECK(dd::test::files_under((d / "inf").string()).empty());
  // A constant mass loss: the plot's contour levels used to be stepped through for ever.
  const std::string flat = edited_results(d, "mass_loss_kg", "0.5");
  const auto t0 = std::chrono::steady_clock::now();
  CHECK(dem_iso(flat + " " + kMeasurements + " --out " + (d / "flat").string(), (d / "flat.log").string()) == 0);
  CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 60.0);
  CHECK(fs::exists(d / "flat" / "report.md"));
  CHECK(fs::exists(d / "flat" / "ced0_mass_loss_kg_w50mm.png"));
  // On a full disk: exit 4 and no report without its plots (nor plots without the report).
  CHECK(dem_iso(kResults + " " + kMeasurements + " --out " + (d / "full").string(), (d / "full.log").string(), 20000) ==
        dd::kExitIoError);
  CHECK(dd::test::files_under((d / "full").string()).empty());
}

TEST_CASE("plot ticks terminate on constant, huge and non-finite ranges", "[reliability][iso]") {
  for (const auto& [lo, hi] : std::vector<std::pair<double, double>>{
           {0.5, 0.5 + 1e-17}, {1e20, 1e20}, {0, std::numeric_limits<double>::infinity()}, {std::nan(""), 1}}) {
    const auto t = plot::nice_ticks(lo, hi, 10);
    CHECK_FALSE(t.empty());
    CHECK(t.size() < 100);
  }
}
