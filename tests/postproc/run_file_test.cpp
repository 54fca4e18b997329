#include <catch2/catch.hpp>
#include <hdf5.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>

#include "postproc/batch/measure.hpp"
#include "postproc/errors.hpp"
#include "postproc/io/liggghts_dump.hpp"
#include "postproc/io/run_file.hpp"
#include "postproc/particles/synthetic_heap.hpp"
#include "solver/case/case_file.hpp"
#include "solver/io/h5.hpp"
#include "solver/io/run_file.hpp"
#include "tests/postproc/test_helpers.hpp"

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

namespace {

namespace h5 = dd::h5;

/// A copy of a good run file with one thing changed through the HDF5 API (file opened read-write).
std::string broken_copy(const std::string& good, const std::string& name, const std::function<void(hid_t)>& edit) {
  const std::string path = std::filesystem::path(good).parent_path().string() + "/" + name;
  std::filesystem::copy_file(good, path, std::filesystem::copy_options::overwrite_existing);
  const h5::Handle f(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT));
  REQUIRE(f.get() >= 0);
  edit(f);
  return path;
}

/// Replaces a string attribute by a fixed-length one of `width` bytes (other tools, e.g. h5py, write these).
void fixed_string_attr(hid_t obj, const char* name, const std::string& v, std::size_t width, H5T_str_t pad,
                       H5T_cset_t cset) {
  if (H5Aexists(obj, name) > 0) H5Adelete(obj, name);
  const h5::Handle type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type, width);
  H5Tset_strpad(type, pad);
  H5Tset_cset(type, cset);
  const h5::Handle space(H5Screate(H5S_SCALAR));
  const h5::Handle a(H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT));
  std::string bytes(width, pad == H5T_STR_SPACEPAD ? ' ' : '\0');
  bytes.replace(0, v.size(), v);
  REQUIRE(H5Awrite(a, type, bytes.data()) >= 0);
}

}  // namespace

TEST_CASE("run file strings: variable- or fixed-length, any padding, ASCII or UTF-8", "[postproc][runfile]") {
  const std::string dir = test::fresh_dir("run_strings");
  SyntheticScene sc;
  const Particles heap = synthetic_heap(sc, 0.004, 1);
  write_run_file(dir + "/good.h5", sc.geometry, {{"settled", 0.5, heap}, {"end", 1.0, heap}}, 1.0, "flow");
  const std::string path = broken_copy(dir + "/good.h5", "fixed.h5", [](hid_t f) {
    const h5::Handle snaps = h5::open_group(f, "snapshots");
    fixed_string_attr(snaps, "final", "s001", 4, H5T_STR_NULLPAD, H5T_CSET_ASCII);  // fills its width
    fixed_string_attr(h5::open_group(snaps, "s000"), "label", "settled", 10, H5T_STR_SPACEPAD, H5T_CSET_UTF8);
    fixed_string_attr(h5::open_group(snaps, "s001"), "label", "end", 3, H5T_STR_NULLPAD, H5T_CSET_UTF8);
    fixed_string_attr(h5::open_group(f, "summary"), "flow_state", "arching", 8, H5T_STR_NULLTERM, H5T_CSET_ASCII);
  });
  const RunSnapshot s = read_run_file(path);
  CHECK(s.snapshot_name == "s001");
  CHECK(s.snapshot_label == "end");
  CHECK(s.flow_state == "arching");
  CHECK(read_run_file(path, "settled").snapshot_name == "s000");
  using Names = std::vector<std::pair<std::string, std::string>>;
  CHECK(list_snapshots(path) == Names{{"s000", "settled"}, {"s001", "end"}});
  CHECK(list_snapshots(dir + "/good.h5") == Names{{"s000", "settled"}, {"s001", "end"}});
}

TEST_CASE("run file layout errors: InputError naming the file and the missing or bad object", "[postproc][runfile]") {
  const std::string dir = test::fresh_dir("run_layout");
  SyntheticScene sc;
  const Particles heap = synthetic_heap(sc, 0.004, 1);
  const std::string good = dir + "/good.h5";
  write_run_file(good, sc.geometry, {{"end", 1.0, heap}}, 1.0, "flow");
  const auto s000 = [](hid_t f) { return h5::open_group(f, "snapshots/s000"); };
  const auto expect = [&](const std::string& name, const std::function<void(hid_t)>& edit, const std::string& msg) {
    const std::string path = broken_copy(good, name, edit);
    CHECK_THROWS_AS(read_run_file(path), InputError);
    CHECK_THROWS_WITH(read_run_file(path), Catch::Contains(name + ": " + msg));
  };
  expect("no_geometry.h5", [](hid_t f) { H5Ldelete(f, "geometry", H5P_DEFAULT); }, "missing group /geometry");
  expect("no_slot.h5", [](hid_t f) { H5Adelete(h5::open_group(f, "geometry"), "slot_width_m"); },
         "missing attribute /geometry slot_width_m");
  expect("text_width.h5",
         [](hid_t f) {
           const h5::Handle g = h5::open_group(f, "geometry");
           H5Adelete(g, "upper_width_m");
           h5::write_attr(g, "upper_width_m", std::string("wide"));
         },
         "attribute /geometry upper_width_m is not a number");
  expect("no_snapshots.h5", [](hid_t f) { H5Ldelete(f, "snapshots", H5P_DEFAULT); }, "missing group /snapshots");
  expect("no_final.h5", [](hid_t f) { H5Adelete(h5::open_group(f, "snapshots"), "final"); },
         "missing attribute /snapshots final");
  expect("number_final.h5",
         [](hid_t f) {
           const h5::Handle g = h5::open_group(f, "snapshots");
           H5Adelete(g, "final");
           h5::write_attr(g, "final", 3.0);
         },
         "attribute /snapshots final is not a string");
  expect("bad_final.h5",
         [](hid_t f) {
           const h5::Handle g = h5::open_group(f, "snapshots");
           H5Adelete(g, "final");
           h5::write_attr(g, "final", std::string("s009"));
         },
         "snapshot /snapshots/s009 does not exist");
  expect("no_radius.h5", [&](hid_t f) { H5Ldelete(s000(f), "radius_m", H5P_DEFAULT); }, "missing dataset radius_m");
  expect("radius_n_by_1.h5",
         [&](hid_t f) {  // a column, not a vector: rejected although dd::h5::read_doubles would take it
           const h5::Handle g = s000(f);
           H5Ldelete(g, "radius_m", H5P_DEFAULT);
           const hsize_t dims[2] = {heap.size(), 1};
           const h5::Handle space(H5Screate_simple(2, dims, nullptr));
           const h5::Handle d(H5Dcreate2(g, "radius_m", H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT,
                                         H5P_DEFAULT));
           REQUIRE(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, heap.radius_m.data()) >= 0);
         },
         "dataset radius_m has the wrong shape");
  expect("flat_position.h5",
         [&](hid_t f) {
           H5Ldelete(s000(f), "position_m", H5P_DEFAULT);
           h5::write_dataset(s000(f), "position_m", std::vector<double>(3 * heap.size()));
         },
         "dataset position_m has the wrong shape");
  expect("position_group.h5",
         [&](hid_t f) {
           H5Ldelete(s000(f), "position_m", H5P_DEFAULT);
           h5::create_group(s000(f), "position_m");
         },
         "dataset position_m has the wrong shape");
  expect("short_radius.h5",
         [&](hid_t f) {
           H5Ldelete(s000(f), "radius_m", H5P_DEFAULT);
           h5::write_dataset(s000(f), "radius_m", std::vector<double>(heap.size() - 1, 0.004));
         },
         "/snapshots/s000: position_m and radius_m hold different particle counts");
  CHECK_THROWS_WITH(read_run_file(good, "nope"), Catch::Contains("good.h5: no snapshot named or labelled 'nope'"));
}
