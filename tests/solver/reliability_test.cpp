// Issue 26 in the solver: a full disk never publishes a file (run file, packing, checkpoint, deck), damaged
// checkpoints and packings give one-line errors, outputs never overwrite inputs, and the resource guards refuse a
// run that would hang or exhaust memory before it starts (docs/architecture.md, "Reliability").
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "solver/case/case_file.hpp"
#include "solver/core/errors.hpp"
#include "solver/io/h5.hpp"
#include "solver/io/liggghts_export.hpp"
#include "solver/io/liggghts_import.hpp"
#include "solver/io/run_file.hpp"
#include "solver/io/safe_file.hpp"
#include "solver/run/drawdown_run.hpp"
#include "solver/run/setup.hpp"
#include "solver/sim/insertion.hpp"
#include "tests/fault_injection.hpp"

using namespace dd;
namespace fs = std::filesystem;
using dd::test::slurp;

namespace {

const std::string kCase = std::string(DD_SOURCE_DIR) + "/data/cases/small.toml";
// A run of 37 steps (the flaps open at 2 ms, 0.5 ms of flow): 0.1 s, and a 227 kB run file.
const std::string kShort = " --threads 1 --quiet --set fill.settle_min_time_s=0 --set fill.settle_max_time_s=0.002"
                           " --set time.flow_time_s=0.0005";
// 148 steps with a checkpoint every 37: --halt-after-steps 60 leaves the one of step 37.
const std::string kCheckpointed = " --threads 1 --quiet --set fill.settle_min_time_s=0"
                                  " --set fill.settle_max_time_s=0.002 --set time.flow_time_s=0.002"
                                  " --set output.checkpoint_interval_s=0.0005";

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::path(DD_BINARY_DIR) / "tests" / "solver" / ("reliability_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

int dem_run(const std::string& args, const fs::path& log, long long file_limit = -1) {
  return dd::test::run_shell(std::string(DEM_RUN_EXE) + " " + args, log.string(), file_limit);
}

CaseConfig short_case() {
  return load_case(kCase, {"fill.settle_min_time_s=0", "fill.settle_max_time_s=0.002", "time.flow_time_s=0.0005"});
}

}  // namespace

TEST_CASE("checked writer: a full disk leaves neither the file nor its temporary", "[reliability][full_disk]") {
  const fs::path d = fresh_dir("writer");
  const std::string out = (d / "a.txt").string();
  {
    dd::test::FileSizeLimit full(100);
    CHECK_THROWS_WITH(io::write_file_atomic(out, std::string(1000, 'x')), Catch::Contains("write failed"));
  }
  CHECK(dd::test::files_under(d.string()).empty());
  // Under the limit the same call publishes the file whole.
  io::write_file_atomic(out, "complete\n");
  CHECK(slurp(out) == "complete\n");
  CHECK(dd::test::files_under(d.string()) == std::vector<std::string>{"a.txt"});
}

TEST_CASE("OutputSet: outputs of one command appear together or not at all", "[reliability][full_disk]") {
  const fs::path d = fresh_dir("output_set");
  SECTION("a failed second write removes the first one's temporary") {
    io::OutputSet set;
    set.add((d / "small.txt").string(), "ok");
    dd::test::FileSizeLimit full(100);
    CHECK_THROWS_AS(set.add((d / "big.txt").string(), std::string(1000, 'y')), dd::IoError);
  }
  SECTION("never committed: nothing published") {
    io::OutputSet set;
    set.add((d / "one.txt").string(), "1");
    set.add((d / "two.txt").string(), "2");
  }
  SECTION("a failed rename takes back what was already published") {
    io::OutputSet set;
    set.add((d / "one.txt").string(), "1");
    set.adopt((d / "missing.part").string(), (d / "two.txt").string());  // a temporary that is not there
    CHECK_THROWS_AS(set.commit(), dd::IoError);
  }
  CHECK(dd::test::files_under(d.string()).empty());
  io::OutputSet set;
  set.add((d / "one.txt").string(), "1");
  set.add((d / "two.txt").string(), "2");
  set.commit();
  CHECK(dd::test::files_under(d.string()) == std::vector<std::string>{"one.txt", "two.txt"});
}

TEST_CASE("run file and packing writers on a full disk: IoError, no file, no .part", "[reliability][full_disk]") {
  const fs::path d = fresh_dir("h5_writers");
  const CaseConfig c = short_case();
  const auto ins = insert_upper_box(c, 200);
  RunResult r;
  Snapshot s;
  s.label = "end";
  s.id = ins.particles.id;
  s.x = ins.particles.x;
  s.v = s.w = std::vector<Vec3>(ins.particles.size(), Vec3::Zero());
  s.radius = ins.particles.radius;
  r.snapshots = {s};
  {
    dd::test::FileSizeLimit full(4096);
    CHECK_THROWS_WITH(io::write_run_file((d / "run.h5").string(), c, r), Catch::Contains("write failed"));
    CHECK_THROWS_WITH(io::write_packing((d / "pack.h5").string(), c, ins.particles, ins.top_z_m),
                      Catch::Contains("write failed"));
  }
  CHECK(dd::test::files_under(d.string()).empty());
  // The same calls without the limit write files that read back.
  io::write_packing((d / "pack.h5").string(), c, ins.particles, ins.top_z_m);
  CHECK(io::read_packing((d / "pack.h5").string(), c).particles.size() == 200);
}

TEST_CASE("dem-run on a full disk: exit 4, one line, no run file, no crash at exit", "[reliability][full_disk]") {
  const fs::path d = fresh_dir("dem_run_full");
  const std::string out = (d / "run.h5").string();
  // 100 kB: the run file (227 kB) does not fit. Before: the half file was renamed into place and the process
  // segfaulted in libhdf5 at exit (rc 139).
  CHECK(dem_run(kCase + kShort + " --out " + out, d / "full.log", 100000) == kExitIoError);
  const std::string log = slurp((d / "full.log").string());
  CHECK(log.find("write failed") != std::string::npos);
  CHECK(dd::test::line_count(log) == 1);
  CHECK(dd::test::files_under(d.string()) == std::vector<std::string>{"full.log"});

  SECTION("--save-packing that does not fit: exit 4 and neither file") {
    CHECK(dem_run(kCase + kShort + " --out " + out + " --save-packing " + (d / "p.h5").string(), d / "p.log", 20000) ==
          kExitIoError);
    CHECK_FALSE(fs::exists(d / "p.h5"));
    CHECK_FALSE(fs::exists(d / "p.h5.part"));
    CHECK_FALSE(fs::exists(out));
  }
  SECTION("with room the same run writes its file") {
    CHECK(dem_run(kCase + kShort + " --out " + out, d / "ok.log") == kExitOk);
    CHECK(h5::exists(h5::open_file(out), "summary"));
  }
}

TEST_CASE("LIGGGHTS export on a full disk leaves no half deck", "[reliability][full_disk][liggghts]") {
  const fs::path d = fresh_dir("export_full");
  const CaseConfig c = short_case();
  {
    dd::test::FileSizeLimit full(2000);  // in.drawdown fits, particles.data does not
    CHECK_THROWS_AS(io::export_liggghts(c, (d / "deck").string(), {}), dd::IoError);
  }
  CHECK_FALSE(fs::exists(d / "deck"));  // the folder the call created is gone again
  fs::create_directories(d / "existing");
  {
    dd::test::FileSizeLimit full(2000);
    CHECK_THROWS_AS(io::export_liggghts(c, (d / "existing").string(), {}), dd::IoError);
  }
  CHECK(dd::test::files_under((d / "existing").string()).empty());
  const auto res = io::export_liggghts(c, (d / "deck").string(), {});
  CHECK(dd::test::files_under((d / "deck").string()).size() == res.files.size());
}

TEST_CASE("checkpoints carry a version and a checksum, damage is a one-line error, never a crash",
          "[reliability][checkpoint]") {
  const fs::path d = fresh_dir("checkpoint");
  const std::string out = (d / "run.h5").string(), ckpt = out + ".ckpt";
  const std::string args = kCase + kCheckpointed + " --out " + out;
  REQUIRE(dem_run(args + " --halt-after-steps 60", d / "halt.log") == 137);
  REQUIRE(fs::exists(ckpt));
  const std::string good = slurp(ckpt);
  REQUIRE(good.compare(0, 8, "DDCKPT03") == 0);

  auto resume = [&](const std::string& bytes) {
    dd::test::write_bytes(ckpt, bytes);
    const int rc = dem_run(args + " --resume", d / "resume.log");
    return std::pair{rc, slurp((d / "resume.log").string())};
  };
  SECTION("a flipped bit in the payload: checksum mismatch") {
    for (unsigned seed = 1; seed <= 5; ++seed) {
      std::string bad = good;
      bad[24 + seed * 977 % (bad.size() - 24)] ^= 0x10;
      const auto [rc, log] = resume(bad);
      CHECK(rc == kExitIoError);
      CHECK(log.find("checksum mismatch") != std::string::npos);
      CHECK(dd::test::line_count(log) == 1);
    }
  }
  SECTION("truncated: a clear error") {
    for (std::size_t n : {std::size_t{3}, std::size_t{12}, std::size_t{30}, good.size() / 2, good.size() - 1}) {
      const auto [rc, log] = resume(good.substr(0, n));
      CHECK(rc == kExitIoError);
      CHECK((log.find("truncated") != std::string::npos ||
             log.find("not a drawdown-dem checkpoint") != std::string::npos));
    }
  }
  SECTION("another format version or another file") {
    std::string v9 = good;
    v9[6] = '9';
    auto [rc, log] = resume(v9);
    CHECK(rc == kExitIoError);
    CHECK(log.find("format 93 is not one this build reads") != std::string::npos);
    std::tie(rc, log) = resume(std::string(4096, 'x'));
    CHECK(rc == kExitIoError);
    CHECK(log.find("not a drawdown-dem checkpoint") != std::string::npos);
  }
  SECTION("the intact checkpoint resumes") {
    const auto [rc, log] = resume(good);
    CHECK(rc == kExitOk);
    CHECK(fs::exists(out));
    CHECK_FALSE(fs::exists(ckpt));
  }
}

TEST_CASE("checkpoint writes on a full disk keep the previous checkpoint", "[reliability][checkpoint][full_disk]") {
  const fs::path d = fresh_dir("checkpoint_full");
  const std::string out = (d / "run.h5").string(), ckpt = out + ".ckpt";
  const std::string args = kCase + kCheckpointed + " --out " + out;
  REQUIRE(dem_run(args + " --halt-after-steps 60", d / "halt.log") == 137);
  const std::string before = slurp(ckpt);
  REQUIRE(before.size() > 10000);
  // Resumed with too little room for the next checkpoint: exit 4; the old checkpoint is still there, intact.
  CHECK(dem_run(args + " --resume", d / "full.log", static_cast<long long>(before.size() / 2)) == kExitIoError);
  CHECK(slurp(ckpt) == before);
  CHECK_FALSE(fs::exists(ckpt + ".part"));
  CHECK_FALSE(fs::exists(out));
}

TEST_CASE("packing reader: damaged, truncated and non-finite packings are errors, not crashes or particles",
          "[reliability][packing]") {
  const fs::path d = fresh_dir("packing_read");
  const CaseConfig c = short_case();
  const auto ins = insert_upper_box(c, 300);
  const std::string pack = (d / "pack.h5").string();
  io::write_packing(pack, c, ins.particles, ins.top_z_m);
  const std::string good = slurp(pack);
  const std::string bad = (d / "bad.h5").string();
  int refused = 0;
  for (unsigned seed = 1; seed <= 60; ++seed) {
    dd::test::write_bytes(bad, dd::test::flip_bits(good, seed, 6, 4096));  // metadata lives at the front
    try {
      (void)io::read_packing(bad, c);
    } catch (const dd::IoError&) {
      ++refused;
    } catch (const dd::ConfigError&) {
      ++refused;
    }
  }
  CHECK(refused > 0);  // and the loop ended: no crash
  for (std::size_t n : {std::size_t{0}, std::size_t{100}, good.size() / 2}) {
    dd::test::write_bytes(bad, good.substr(0, n));
    CHECK_THROWS_AS(io::read_packing(bad, c), dd::IoError);
  }
  Particles nan_p = ins.particles;
  nan_p.x[7] = Vec3(std::nan(""), 0, 0.01);
  io::write_packing(bad, c, nan_p, ins.top_z_m);
  CHECK_THROWS_WITH(io::read_packing(bad, c), Catch::Contains("not a finite number"));
}

TEST_CASE("outputs that name an input are refused before anything is written", "[reliability][clash]") {
  const fs::path d = fresh_dir("clash");
  const std::string case_copy = (d / "case.toml").string();
  fs::copy_file(kCase, case_copy);
  const std::string before = slurp(case_copy);
  auto clash = [&](const std::string& args, const std::string& log) {
    CHECK(dem_run(case_copy + kShort + " " + args, d / log) == kExitConfigError);
    CHECK(slurp((d / log).string()).find("is also an input") != std::string::npos);
  };
  clash("--out " + case_copy, "a.log");
  clash("--out " + (d / "r.h5").string() + " --save-packing " + case_copy, "b.log");
  clash("--out " + (d / "." / "case.toml").string(), "c.log");  // the same file by another spelling of its path
  clash("--export-liggghts " + d.string(), "e.log");                // the deck's case.toml is the input
  CHECK(slurp(case_copy) == before);
  CHECK_FALSE(fs::exists(d / "r.h5"));
}

TEST_CASE("dem-import-liggghts refuses --out onto its own dump and a NaN time step", "[reliability][clash][liggghts]") {
  const fs::path d = fresh_dir("import");
  const CaseConfig c = load_case(kCase);
  std::ofstream(d / "case.toml") << c.resolved_toml;
  const std::string dump = "ITEM: TIMESTEP\n100\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff ff\n-1 1\n-1 1\n-1 1\n"
                           "ITEM: ATOMS id type x y z vx vy vz omegax omegay omegaz radius\n"
                           "1 1 0 0 0.02 0 0 0 0 0 0 0.004\n";
  std::ofstream(d / "a.dump") << dump;
  std::ofstream(d / "b.dump") << dump;
  std::ofstream(d / "liggghts_export.txt") << "dt_s = 1e-5\nopen_step = 100\nsnapshot = settled a.dump\nsnapshot = end b.dump\n";
  const std::string imp = std::string(DEM_IMPORT_LIGGGHTS) + " --dir " + d.string();
  CHECK(dd::test::run_shell(imp + " --out " + (d / "b.dump").string(), (d / "o.log").string()) == kExitConfigError);
  CHECK(slurp((d / "o.log").string()).find("is also an input") != std::string::npos);
  CHECK(slurp((d / "b.dump").string()) == dump);
  CHECK(dd::test::run_shell(imp + " --packing-out " + (d / "case.toml").string(), (d / "p.log").string()) ==
        kExitConfigError);
  CHECK(slurp((d / "p.log").string()).find("is also an input") != std::string::npos);
  // The same deck with distinct outputs imports (the refusals above were about the paths only).
  CHECK(dd::test::run_shell(imp + " --out " + (d / "ok.h5").string(), (d / "ok.log").string()) == kExitOk);
  std::ofstream(d / "liggghts_export.txt") << "dt_s = nan\nopen_step = 100\nsnapshot = settled a.dump\nsnapshot = end b.dump\n";
  CHECK(dd::test::run_shell(imp + " --out " + (d / "r.h5").string(), (d / "n.log").string()) == kExitConfigError);
  CHECK(slurp((d / "n.log").string()).find("bad dt_s 'nan'") != std::string::npos);
  CHECK_FALSE(fs::exists(d / "r.h5"));
}

TEST_CASE("a dump header claiming 1e18 atoms is refused at once", "[reliability][liggghts]") {
  const fs::path d = fresh_dir("dump_count");
  std::ofstream(d / "huge.dump") << "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1000000000000000000\n"
                                    "ITEM: BOX BOUNDS ff ff ff\n-1 1\n-1 1\n-1 1\nITEM: ATOMS id x y z radius\n1 0 0 0 0.001\n";
  const auto t0 = std::chrono::steady_clock::now();
  CHECK_THROWS_WITH(io::read_dump_custom((d / "huge.dump").string(), io::DumpColumns::kPositions),
                    Catch::Contains("promises 1000000000000000000 atoms"));
  CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 5.0);
  CHECK_THROWS_WITH(io::read_dump_custom("/dev/zero"), Catch::Contains("not a regular file"));
}

TEST_CASE("resource guards refuse runs that would hang or exhaust memory, before any work", "[reliability][guards]") {
  const fs::path d = fresh_dir("guards");
  auto refused = [&](const std::string& set, const std::string& expect) {
    const auto t0 = std::chrono::steady_clock::now();
    const int rc = dem_run(kCase + " --quiet --threads 1 " + set + " --out " + (d / "x.h5").string(), d / "g.log");
    const std::string log = slurp((d / "g.log").string());
    CHECK(rc == kExitConfigError);
    CHECK(log.find(expect) != std::string::npos);
    CHECK(dd::test::line_count(log) == 1);
    CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 10.0);
    CHECK_FALSE(fs::exists(d / "x.h5"));
  };
  refused("--set time.dt_s=1e-300", "time steps");
  refused("--set guards.check_interval_steps=1000000000", "longer than the whole run");
  refused("--set particles.radius_min_m=1e-5 --set particles.radius_max_m=1e-5", "particles");
  refused("--set fill.particle_count=10000000", "particles");
  // /dev/zero as the case: not a regular file (it used to be read for ever).
  CHECK(dem_run("/dev/zero --quiet", d / "z.log") == kExitConfigError);
  CHECK(slurp((d / "z.log").string()).find("not a regular file") != std::string::npos);

  SECTION("--allow-large lifts the size limits (a cluster run), not the impossible interval") {
    CHECK(dem_run(kCase + " --check --allow-large --set fill.particle_count=3000000", d / "l.log") == kExitOk);
    CHECK(dem_run(kCase + " --check --set fill.particle_count=3000000", d / "l2.log") == kExitConfigError);
    CHECK(dem_run(kCase + " --check --allow-large --set guards.check_interval_steps=1000000000", d / "l3.log") ==
          kExitConfigError);
  }
  SECTION("the bundled case passes") {
    CHECK_NOTHROW(check_resources(load_case(kCase), ResourceLimits{}));
    const ResourceEstimate e = estimate_resources(load_case(kCase));
    CHECK(e.particles == Approx(static_cast<double>(particle_count_for_fill(load_case(kCase)))).margin(1.0));
  }
}
