// Issue 26 in dem-angles: a full disk publishes nothing, damaged run files are skipped rather than crashing
// libhdf5, non-finite particles are refused, outputs never overwrite inputs, and a batch that fails leaves none
// of its outputs (docs/architecture.md, "Reliability").
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>

#include "postproc/errors.hpp"
#include "postproc/io/liggghts_dump.hpp"
#include "postproc/io/run_file.hpp"
#include "postproc/particles/synthetic_heap.hpp"
#include "tests/fault_injection.hpp"
#include "tests/postproc/test_helpers.hpp"

using namespace dd::postproc;
namespace fs = std::filesystem;
using dd::test::slurp;

namespace {

int angles(const std::string& args, const std::string& log, long long file_limit = -1) {
  return dd::test::run_shell(std::string("'") + DEM_ANGLES_EXE + "' " + args, log, file_limit);
}

/// A small heap run file (about 1,600 particles, 150 kB).
std::string small_run(const std::string& path, double radius_m = 0.008) {
  SyntheticScene sc;
  write_run_file(path, sc.geometry, {{"end", 1.0, synthetic_heap(sc, radius_m, 1)}}, 1.0, "flow");
  return path;
}

}  // namespace

TEST_CASE("dem-angles writers on a full disk: exit 4, no output, no temporary, no crash", "[postproc][reliability]") {
  const std::string d = test::fresh_dir("rel_full");
  // synth-heap: the run file and the dump together. It used to publish an 8 kB run file and segfault (rc 139).
  CHECK(angles("synth-heap --out " + d + "/h.h5 --dump " + d + "/h.dump", d + "/heap.log", 8192) == 4);
  CHECK(slurp(d + "/heap.log").find("write failed") != std::string::npos);
  CHECK(dd::test::files_under(d) == std::vector<std::string>{"heap.log"});
  // synth-photo: photo and calibration together.
  CHECK(angles("synth-photo --out " + d + "/p.png --calib-out " + d + "/p.toml", d + "/photo.log", 4096) == 4);
  CHECK_FALSE(fs::exists(d + "/p.png"));
  CHECK_FALSE(fs::exists(d + "/p.toml"));
  // A batch: CSV, aggregate CSV, JSON and annotated PNGs all or none.
  const std::string run = small_run(d + "/run.h5");
  CHECK(angles(run + " --out-dir " + d + "/out", d + "/batch.log", 2000) == 4);
  CHECK(dd::test::files_under(d + "/out").empty());
  // With room, the same commands write every output.
  CHECK(angles(run + " --out-dir " + d + "/out", d + "/batch_ok.log") == 0);
  CHECK(dd::test::files_under(d + "/out") ==
        std::vector<std::string>{"angles.csv", "angles.json", "angles_by_opening.csv", "run_annotated.png"});
}

TEST_CASE("a batch that fails leaves none of its outputs, not even the annotated images of good inputs",
          "[postproc][reliability]") {
  const std::string d = test::fresh_dir("rel_batch");
  fs::create_directories(d + "/in");
  small_run(d + "/in/a.h5");
  test::write_file(d + "/in/b.h5", "\x89HDF\r\n\x1a\n but nothing else");
  CHECK(angles(d + "/in --out-dir " + d + "/out", d + "/fail.log") == 2);
  CHECK(dd::test::files_under(d + "/out").empty());
  // --keep-going: the good input's outputs, the bad one skipped, exit 2 for it.
  CHECK(angles(d + "/in --out-dir " + d + "/out --keep-going", d + "/kg.log") == 2);
  CHECK(fs::exists(d + "/out/a_annotated.png"));
  CHECK(fs::exists(d + "/out/angles.csv"));
  CHECK(dd::test::files_under(d + "/out").size() == 4);
}

TEST_CASE("damaged and truncated run files: exit 2 or a result, never a crash, --keep-going skips them",
          "[postproc][reliability][corrupt]") {
  const std::string d = test::fresh_dir("rel_corrupt");
  const std::string good = slurp(small_run(d + "/good.h5"));
  int crashed = 0, refused = 0;
  for (unsigned seed = 1; seed <= 40; ++seed) {
    const std::string bad = d + "/bad" + std::to_string(seed) + ".h5";
    dd::test::write_bytes(bad, dd::test::flip_bits(good, seed, 4, 8000));
    const int rc = angles(bad, d + "/c.log");
    crashed += rc > 128 || rc < 0;
    refused += rc == 2;
    if (rc == 2) CHECK(dd::test::line_count(slurp(d + "/c.log")) == 1);
    fs::remove(bad);
  }
  CHECK(crashed == 0);
  CHECK(refused > 0);
  for (std::size_t n : {std::size_t{8}, std::size_t{600}, good.size() / 3, good.size() - 10}) {
    dd::test::write_bytes(d + "/cut.h5", good.substr(0, n));
    CHECK(angles(d + "/cut.h5", d + "/t.log") == 2);
    CHECK(slurp(d + "/t.log").find("cut.h5") != std::string::npos);
  }
  // A library crash contained: the probe in a child process reports the file as damaged.
  CHECK(angles(d + "/cut.h5 " + d + "/good.h5 --keep-going --csv " + d + "/t.csv", d + "/kg.log") == 2);
  CHECK(fs::exists(d + "/t.csv"));
  CHECK(slurp(d + "/kg.log").find("skipped") != std::string::npos);
}

TEST_CASE("a run file on which libhdf5 crashes is bad input, --keep-going skips it",
          "[postproc][reliability][corrupt]") {
  const std::string d = test::fresh_dir("rel_crasher");
  REQUIRE(angles("synth-heap --radius-mm 8 --out " + d + "/heap.h5", d + "/synth.log") == 0);
  dd::test::write_bytes(d + "/bad.h5", dd::test::hdf5_crasher(slurp(d + "/heap.h5")));
  CHECK(angles(d + "/bad.h5", d + "/bad.log") == 2);  // was a segfault inside libhdf5 (rc 139)
  CHECK(dd::test::line_count(slurp(d + "/bad.log")) == 1);
  CHECK(slurp(d + "/bad.log").find("bad.h5") != std::string::npos);
  CHECK(angles(d + "/bad.h5 " + d + "/heap.h5 --keep-going --csv " + d + "/a.csv", d + "/kg.log") == 2);
  CHECK(dd::test::line_count(slurp(d + "/a.csv")) == 5);  // header + the good file's 4 sides
}

TEST_CASE("run files with NaN positions, radii or geometry are bad input, not an AOR of 0", "[postproc][reliability]") {
  const std::string d = test::fresh_dir("rel_nan");
  SyntheticScene sc;
  Particles p = synthetic_heap(sc, 0.008, 1);
  Particles nan_x = p;
  nan_x.position_m[5].x() = std::nan("");
  write_run_file(d + "/x.h5", sc.geometry, {{"end", 1.0, nan_x}}, 1.0, "flow");
  CHECK_THROWS_WITH(read_run_file(d + "/x.h5"), Catch::Contains("not a finite number"));
  CHECK(angles(d + "/x.h5", d + "/x.log") == 2);
  Particles nan_r = p;
  nan_r.radius_m[3] = std::nan("");
  write_run_file(d + "/r.h5", sc.geometry, {{"end", 1.0, nan_r}}, 1.0, "flow");
  CHECK_THROWS_WITH(read_run_file(d + "/r.h5"), Catch::Contains("radius"));
  auto g = sc.geometry;
  g.slot_width_m = std::nan("");
  write_run_file(d + "/g.h5", g, {{"end", 1.0, p}}, 1.0, "flow");
  CHECK_THROWS_WITH(read_run_file(d + "/g.h5"), Catch::Contains("slot_width_m is not a finite number"));
  write_run_file(d + "/ok.h5", sc.geometry, {{"end", 1.0, p}}, 1.0, "flow");
  CHECK_NOTHROW(read_run_file(d + "/ok.h5"));
}

TEST_CASE("dumps: a header claiming 1e18 atoms, NaN positions and /dev/zero are refused at once",
          "[postproc][reliability]") {
  const std::string d = test::fresh_dir("rel_dump");
  test::write_file(d + "/huge.dump", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1e18\nITEM: BOX BOUNDS ff ff ff\n"
                                     "0 1\n0 1\n0 1\nITEM: ATOMS id type x y z radius\n1 1 0 0 0 0.001\n");
  const auto t0 = std::chrono::steady_clock::now();
  CHECK_THROWS_WITH(read_liggghts_dump(d + "/huge.dump"), Catch::Contains("promises"));
  CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 5.0);
  test::write_file(d + "/nan.dump", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff ff\n"
                                    "0 1\n0 1\n0 1\nITEM: ATOMS id type x y z radius\n1 1 nan 0 0 0.001\n");
  CHECK_THROWS_WITH(read_liggghts_dump(d + "/nan.dump"), Catch::Contains("not a finite number"));
  CHECK_THROWS_AS(read_liggghts_dump("/dev/zero"), InputError);
}

TEST_CASE("dem-angles refuses an output that is one of its inputs", "[postproc][reliability][clash]") {
  const std::string d = test::fresh_dir("rel_clash");
  const std::string run = small_run(d + "/r.h5");
  const std::string before = slurp(run);
  CHECK(angles(run + " --csv " + run, d + "/a.log") == 2);
  CHECK(slurp(d + "/a.log").find("is also an input") != std::string::npos);
  CHECK(angles(run + " --json " + d + "/./r.h5", d + "/b.log") == 2);
  CHECK(angles(run + " --annotate " + run, d + "/c.log") == 2);
  CHECK(angles("render " + run + " --out " + run, d + "/d.log") == 2);
  CHECK(slurp(run) == before);
  CHECK(angles(run + " --csv " + d + "/r.csv", d + "/ok.log") == 0);
}
