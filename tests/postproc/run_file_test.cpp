#include <catch2/catch.hpp>

#include <fstream>
#include <iterator>

#include "postproc/batch/measure.hpp"
#include "postproc/errors.hpp"
#include "postproc/io/liggghts_dump.hpp"
#include "postproc/io/run_file.hpp"
#include "postproc/particles/synthetic_heap.hpp"
#include "test_helpers.hpp"
#include "case/case_file.hpp"
#include "io/run_file.hpp"

using namespace dd::postproc;

TEST_CASE("run file and LIGGGHTS dump of the same heap give the same angles, within 0.5 deg of truth",
          "[postproc][runfile]") {
  const std::string dir = test::fresh_dir("run_vs_dump");
  SyntheticScene sc;
  sc.geometry.slot_width_m = 0.12;
  sc.shear_left_deg = sc.shear_right_deg = 77.5;
  sc.aor_left_deg = sc.aor_right_deg = 40.35;
  const Particles heap = synthetic_heap(sc, 0.003, 11);
  Particles settled = heap;
  for (auto& x : settled.position_m) x.z() += 1.0;  // a different, earlier snapshot
  write_run_file(dir + "/run.h5", sc.geometry, {{"settled", 0.5, settled}, {"end", 6.0, heap}}, 8.36, "flow");
  write_liggghts_dump(dir + "/heap.dump", heap, 600000);
  MeasureOptions o;
  const auto from_run = measure_file(dir + "/run.h5", o);
  MeasureOptions od;
  od.opening_mm = 120;  // the dump carries no geometry; the default apparatus with the 120 mm slot
  const auto from_dump = measure_file(dir + "/heap.dump", od);
  REQUIRE(from_run.size() == 4);
  REQUIRE(from_dump.size() == 4);
  for (std::size_t i = 0; i < 4; ++i) {
    const double truth = from_run[i].quantity == "shear" ? 77.5 : 40.35;
    CHECK(from_run[i].angle_deg == Approx(truth).margin(0.5));
    CHECK(from_dump[i].angle_deg == Approx(from_run[i].angle_deg).margin(1e-3));
    CHECK(from_run[i].opening_mm == Approx(120));
    REQUIRE(from_run[i].mass_loss_kg);
    CHECK(*from_run[i].mass_loss_kg == Approx(8.36));
  }
  SECTION("snapshots by name and label; final by default") {
    CHECK(read_run_file(dir + "/run.h5").snapshot_label == "end");
    CHECK(read_run_file(dir + "/run.h5", "settled").snapshot_name == "s000");
    CHECK(read_run_file(dir + "/run.h5", "s001").snapshot_label == "end");
    CHECK_THROWS_WITH(read_run_file(dir + "/run.h5", "nope"), Catch::Contains("no snapshot named or labelled 'nope'"));
    CHECK(list_snapshots(dir + "/run.h5").size() == 2);
    CHECK(measure_run_angles(dir + "/run.h5").get(Quantity::aor, Side::left).angle_deg ==
          Approx(from_run[2].angle_deg));
  }
}

TEST_CASE("run file errors: missing file is I/O, not HDF5 or truncated is bad input", "[postproc][runfile]") {
  const std::string dir = test::fresh_dir("run_bad");
  CHECK_THROWS_AS(read_run_file(dir + "/none.h5"), IoError);
  test::write_file(dir + "/text.h5", "hello");
  CHECK_THROWS_WITH(read_run_file(dir + "/text.h5"), Catch::Contains("text.h5: not an HDF5 file"));
  SyntheticScene sc;
  write_run_file(dir + "/ok.h5", sc.geometry, {{"end", 1.0, synthetic_heap(sc, 0.004, 1)}}, 1.0, "flow");
  std::ifstream in(dir + "/ok.h5", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  test::write_file(dir + "/cut.h5", bytes.substr(0, bytes.size() / 2));
  CHECK_THROWS_AS(read_run_file(dir + "/cut.h5"), InputError);
}

#include "postproc/io/case_geometry.hpp"

TEST_CASE("geometry from a case file (solver parser) with postproc error types", "[postproc][case]") {
  const dd::ApparatusGeometry g = load_case_geometry(std::string(DD_SOURCE_DIR) + "/data/cases/small.toml");
  CHECK(g.slot_width_m > 0.0);
  CHECK(g.upper_width_m > g.slot_width_m);
  const std::string dir = test::fresh_dir("case_bad");
  CHECK_THROWS_AS(load_case_geometry(dir + "/none.toml"), IoError);
  test::write_file(dir + "/bad.toml", "[apparatus\n");
  CHECK_THROWS_WITH(load_case_geometry(dir + "/bad.toml"), Catch::Contains("bad.toml"));
  CHECK_THROWS_AS(load_case_geometry(dir + "/bad.toml"), InputError);
}

TEST_CASE("a run file written by the solver reads back: geometry, final snapshot, summary", "[postproc][runfile]") {
  // Guards the contract between dd_solver's writer (UTF-8 strings) and this reader.
  const std::string dir = test::fresh_dir("solver_written");
  const dd::CaseConfig c = dd::load_case(std::string(DD_SOURCE_DIR) + "/data/cases/small.toml");
  SyntheticScene sc;
  sc.geometry = c.apparatus;
  const Particles heap = synthetic_heap(sc, 0.004, 5);
  dd::RunResult r;
  r.mass_initial_kg = 0.65;
  r.mass_loss_kg = 0.5;
  dd::Snapshot s;
  s.label = "end";
  s.time_s = 1.25;
  for (std::size_t i = 0; i < heap.size(); ++i) {
    s.id.push_back(static_cast<std::int64_t>(i));
    s.x.push_back(heap.position_m[i]);
    s.v.push_back(Eigen::Vector3d::Zero());
    s.w.push_back(Eigen::Vector3d::Zero());
    s.radius.push_back(heap.radius_m[i]);
  }
  r.snapshots = {s, s};
  r.snapshots[0].label = "settled";
  dd::io::write_run_file(dir + "/run.h5", c, r);
  const RunSnapshot back = read_run_file(dir + "/run.h5");
  CHECK(back.snapshot_name == "s001");
  CHECK(back.snapshot_label == "end");
  CHECK(back.time_s == 1.25);
  CHECK(back.particles.size() == heap.size());
  CHECK(back.geometry.slot_width_m == c.apparatus.slot_width_m);
  CHECK(back.flow_state == "flow");
  REQUIRE(back.mass_loss_kg);
  CHECK(*back.mass_loss_kg == 0.5);
  CHECK(read_run_file(dir + "/run.h5", "settled").snapshot_name == "s000");
}
