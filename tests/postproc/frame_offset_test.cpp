/// LIGGGHTS dumps in a deck's own frame (--frame-offset), particles outside the apparatus counted, and the warning
/// for fits on too few points (docs/angles.md).
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "postproc/batch/measure.hpp"
#include "postproc/batch/table.hpp"
#include "postproc/io/liggghts_dump.hpp"
#include "postproc/particles/particle_profiles.hpp"
#include "postproc/particles/synthetic_heap.hpp"
#include "tests/postproc/test_helpers.hpp"

using namespace dd::postproc;

namespace {

std::string slurp(const std::string& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto pos = text.find(what); pos != std::string::npos; pos = text.find(what, pos + 1)) ++n;
  return n;
}

/// The default apparatus with a 120 mm slot and a heap of the paper's angles (the dump carries no geometry).
SyntheticScene scene() {
  SyntheticScene sc;
  sc.geometry.slot_width_m = 0.12;
  sc.shear_left_deg = 77.5;
  sc.shear_right_deg = 83.0;
  sc.aor_left_deg = 35.1;
  sc.aor_right_deg = 40.35;
  return sc;
}

/// A deck whose upper floor is at z = 0.4 m, whose depth runs from y = 0 to 0.1 m and whose slot centre is at
/// x = 0.3 m: our origin lies at (0.3, 0.05, 0.4) in its frame.
const Eigen::Vector3d kDeckOrigin(0.3, 0.05, 0.4);

}  // namespace

TEST_CASE("a dump in a deck's own frame gives the same angles as in ours when --frame-offset is given",
          "[postproc][frame]") {
  const std::string dir = test::fresh_dir("frame_offset");
  const Particles ours = synthetic_heap(scene(), 0.003, 21);
  Particles theirs = ours;
  for (auto& x : theirs.position_m) x += kDeckOrigin;
  write_liggghts_dump(dir + "/ours.dump", ours, 1000);
  write_liggghts_dump(dir + "/theirs.dump", theirs, 1000);

  MeasureOptions o;
  o.opening_mm = 120;
  const auto ref = measure_file(dir + "/ours.dump", o);
  MeasureOptions shifted = o;
  shifted.frame_offset_m = kDeckOrigin;
  const auto got = measure_file(dir + "/theirs.dump", shifted);
  REQUIRE(ref.size() == 4);
  REQUIRE(got.size() == 4);
  for (std::size_t i = 0; i < 4; ++i) {
    INFO(ref[i].quantity << " " << ref[i].side);
    REQUIRE(ref[i].angle_deg == ref[i].angle_deg);
    CHECK(got[i].angle_deg == Approx(ref[i].angle_deg).margin(1e-3));
    CHECK(got[i].n_points == ref[i].n_points);
    REQUIRE(got[i].particles_outside);
    CHECK(*got[i].particles_outside == 0);
    CHECK(*got[i].particles == ours.size());
  }

  SECTION("without the offset the particles fall outside and are counted") {
    const auto wrong = measure_file(dir + "/theirs.dump", o);
    REQUIRE(wrong.front().particles_outside);
    CHECK(*wrong.front().particles_outside > ours.size() / 2);
  }
  SECTION("the CLI: --frame-offset, the CSV's particle columns, no note for a dump in the right frame") {
    REQUIRE(test::run_cli(dir + "/theirs.dump --opening-mm 120 --frame-offset 0.3,0.05,0.4 --csv " + dir + "/a.csv",
                          dir + "/ok.log") == 0);
    const std::string csv = slurp(dir + "/a.csv");
    CHECK(csv.find(",mass_loss_kg,particles,particles_outside\n") != std::string::npos);
    CHECK(count_of(csv, "," + std::to_string(ours.size()) + ",0\n") == 4);
    CHECK(slurp(dir + "/ok.log").find("outside the apparatus") == std::string::npos);
    // The same value written as --frame-offset=..., with a negative component (a deck with the slot centre at x < 0).
    Particles neg = ours;
    for (auto& x : neg.position_m) x += Eigen::Vector3d(-0.2, 0.05, 0.4);
    write_liggghts_dump(dir + "/neg.dump", neg, 1000);
    REQUIRE(test::run_cli(dir + "/neg.dump --opening-mm 120 --frame-offset=-0.2,0.05,0.4 --json " + dir + "/n.json",
                          dir + "/neg.log") == 0);
    CHECK(count_of(slurp(dir + "/n.json"), "\"particles_outside\": 0}") == 4);
  }
  SECTION("bad --frame-offset values: exit 2, one line naming the option") {
    for (const std::string bad : {"0.3,0.05", "0.3,0.05,0.4,1", "0.3,nan,0.4", "0.3,inf,0.4", "a,b,c", "0.3,,0.4",
                                  "0.3,0.05,0.4x", "1e999,0,0"}) {
      INFO(bad);
      const std::string log = dir + "/bad.log";
      CHECK(test::run_cli(dir + "/theirs.dump --opening-mm 120 \"--frame-offset=" + bad + "\"", log) == 2);
      const std::string text = slurp(log);
      CHECK(text.find("--frame-offset") != std::string::npos);
      CHECK(count_of(text, "\n") == 1);
    }
  }
}

TEST_CASE("particles outside the apparatus are counted and reported, not dropped silently", "[postproc][frame]") {
  const std::string dir = test::fresh_dir("outside");
  const SyntheticScene sc = scene();
  const Particles heap = synthetic_heap(sc, 0.003, 22);
  Particles p = heap;
  // Seven outside (default apparatus: upper box 0.3 x 0.1 m, lower box 0.6 x 0.18 m, lower floor at z = -0.4 m):
  // three beyond the upper box's depth (|y| > 0.05 m), one beside the upper box, one below the lower floor, one
  // beyond the lower box's side and one beyond its depth.
  for (const Eigen::Vector3d& x : {Eigen::Vector3d(-0.1, 0.06, 0.05), Eigen::Vector3d(-0.1, 0.066, 0.05),
                                  Eigen::Vector3d(-0.094, 0.06, 0.05), Eigen::Vector3d(0.2, 0.0, 0.1),
                                  Eigen::Vector3d(0.0, 0.0, -0.45), Eigen::Vector3d(0.31, 0.0, -0.3),
                                  Eigen::Vector3d(0.0, 0.1, -0.3)}) {
    p.position_m.push_back(x);
    p.radius_m.push_back(0.003);
  }
  CHECK(count_outside_apparatus(heap, sc.geometry) == 0);
  CHECK(count_outside_apparatus(p, sc.geometry) == 7);
  write_liggghts_dump(dir + "/heap.dump", heap, 1);
  write_liggghts_dump(dir + "/spill.dump", p, 1);
  MeasureOptions o;
  o.opening_mm = 120;
  const auto clean = measure_file(dir + "/heap.dump", o);
  const auto rows = measure_file(dir + "/spill.dump", o);
  REQUIRE(rows.size() == 4);
  for (std::size_t i = 0; i < 4; ++i) {
    REQUIRE(rows[i].particles_outside);
    CHECK(*rows[i].particles_outside == 7);
    CHECK(*rows[i].particles == heap.size() + 7);
    CHECK(rows[i].angle_deg == Approx(clean[i].angle_deg).margin(1e-9));  // outside particles are not measured
  }
  const auto notes = measurement_notes(rows);
  REQUIRE(notes.size() == 1);
  CHECK(notes[0].find("7 of " + std::to_string(heap.size() + 7) + " particles") != std::string::npos);
  CHECK(measurement_notes(clean).empty());

  REQUIRE(test::run_cli(dir + "/spill.dump --opening-mm 120 --csv " + dir + "/s.csv --json " + dir + "/s.json",
                        dir + "/s.log") == 0);
  const std::string log = slurp(dir + "/s.log");
  char pct[32];
  std::snprintf(pct, sizeof pct, "(%.3g %%)", 700.0 / static_cast<double>(heap.size() + 7));
  CHECK(log.find("note: " + dir + "/spill.dump: 7 of " + std::to_string(heap.size() + 7) + " particles " + pct +
                 " outside the apparatus, not measured") != std::string::npos);
  CHECK(count_of(slurp(dir + "/s.csv"), "," + std::to_string(heap.size() + 7) + ",7\n") == 4);
  CHECK(count_of(slurp(dir + "/s.json"), "\"particles_outside\": 7}") == 4);
}

TEST_CASE("fits on too few points are warned about, dense ones are not", "[postproc][frame]") {
  SECTION("the threshold, row by row") {
    ResultRow r;
    r.file = "f";
    r.quantity = "shear";
    r.side = "left";
    r.angle_deg = 80.0;
    r.n_points = kMinStableFitPoints;
    CHECK_FALSE(sparse_fit(r));
    r.n_points = kMinStableFitPoints - 1;
    CHECK(sparse_fit(r));
    r.quantity = "surface";  // drum / roi rows are not draw-down profiles
    CHECK_FALSE(sparse_fit(r));
    r.quantity = "aor";
    r.flag = "heap_too_small";  // arching: the whole flat layer is fitted on purpose
    CHECK_FALSE(sparse_fit(r));
    r.flag = "too_few_points";
    r.angle_deg = NAN;
    r.n_points = 0;
    CHECK(sparse_fit(r));
    r.flag = "no_crater";
    CHECK_FALSE(sparse_fit(r));
  }
  SECTION("the same dump: dense over the default fit range, sparse over a narrow one") {
    const std::string dir = test::fresh_dir("sparse_fit");
    write_liggghts_dump(dir + "/heap.dump", synthetic_heap(scene(), 0.003, 23), 1);
    REQUIRE(test::run_cli(dir + "/heap.dump --opening-mm 120 --csv " + dir + "/dense.csv", dir + "/dense.log") == 0);
    const std::string dense = slurp(dir + "/dense.log");
    CHECK(dense.find("warning") == std::string::npos);
    // 45-55 % of the height: about 5 bands of one diameter on a 0.3 m crater wall, 2 on a 0.12 m heap flank.
    REQUIRE(test::run_cli(dir + "/heap.dump --opening-mm 120 --fit-range 0.45,0.55 --csv " + dir + "/sparse.csv",
                          dir + "/sparse.log") == 0);
    const std::string sparse = slurp(dir + "/sparse.log");
    CHECK(count_of(sparse, "dem-angles: warning: " + dir + "/heap.dump: ") == 4);
    CHECK(count_of(sparse, "fewer than " + std::to_string(kMinStableFitPoints) + "): the angle is not stable") >= 1);
    CHECK(sparse.find("heap flank left") != std::string::npos);
    CHECK(sparse.find("crater wall right") != std::string::npos);
  }
}
