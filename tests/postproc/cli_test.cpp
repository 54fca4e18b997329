#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "postproc/image/calibration.hpp"
#include "postproc/image/image_io.hpp"
#include "postproc/image/synthetic_photo.hpp"
#include "tests/postproc/test_helpers.hpp"

using namespace dd::postproc;
namespace fs = std::filesystem;

namespace {
std::string slurp(const std::string& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
}  // namespace

TEST_CASE("dem-angles: batch folder to CSV/JSON, exit codes 2 and 4, no partial outputs", "[postproc][cli]") {
  const std::string dir = test::fresh_dir("cli");
  fs::create_directories(dir + "/in");
  REQUIRE(test::run_cli("synth-photo --shear 78 --aor 29 --seed 3 --opening-mm 120 --out " + dir +
                            "/in/a_120mm.jpg --calib-out " + dir + "/calib.toml",
                        dir + "/synth.log") == 0);
  REQUIRE(test::run_cli("synth-photo --shear 84 --aor 31 --seed 4 --opening-mm 120 --out " + dir +
                            "/in/b_120mm.jpg --calib-out " + dir + "/calib_b.toml",
                        dir + "/synth2.log") == 0);
  // Both synthetic photos share the same camera, so one calibration serves the batch.
  REQUIRE(test::run_cli(dir + "/in --calib " + dir + "/calib.toml --out-dir " + dir + "/out", dir + "/ok.log") == 0);
  const std::string csv = slurp(dir + "/out/angles.csv");
  CHECK(std::count(csv.begin(), csv.end(), '\n') == 9);  // header + 2 files x 4 sides
  CHECK(slurp(dir + "/out/angles_by_opening.csv").find("\n120.0,") != std::string::npos);
  CHECK(slurp(dir + "/out/angles.json").find("\"shear_angle_deg\": {\"mean\": 8") != std::string::npos);
  CHECK(fs::exists(dir + "/out/a_120mm_annotated.png"));
  CHECK(slurp(dir + "/ok.log").find("120.0 mm") != std::string::npos);

  SECTION("bad input: exit 2, one line naming the file, no output file") {
    test::write_file(dir + "/in/c_120mm.png", "");
    CHECK(test::run_cli(dir + "/in --calib " + dir + "/calib.toml --csv " + dir + "/bad.csv", dir + "/bad.log") == 2);
    const std::string log = slurp(dir + "/bad.log");
    CHECK(log.find("c_120mm.png: empty") != std::string::npos);
    CHECK(std::count(log.begin(), log.end(), '\n') == 1);
    CHECK_FALSE(fs::exists(dir + "/bad.csv"));
    for (const auto& e : fs::directory_iterator(dir)) CHECK(e.path().filename().string().find(".part") == std::string::npos);
  }
  SECTION("missing input or calibration: exit 4; bad option value: exit 2") {
    CHECK(test::run_cli(dir + "/nothing.jpg --calib " + dir + "/calib.toml", dir + "/io.log") == 4);
    CHECK(test::run_cli(dir + "/in/a_120mm.jpg --calib " + dir + "/nocalib.toml", dir + "/io2.log") == 4);
    CHECK(test::run_cli(dir + "/in/a_120mm.jpg --calib " + dir + "/calib.toml --fit-range 0.8,0.2", dir + "/fr.log") == 2);
    CHECK(test::run_cli("--mode sideways x.jpg", dir + "/mode.log") == 2);
    CHECK(test::run_cli(dir + "/in/a_120mm.jpg", dir + "/nocal.log") == 2);
  }
  SECTION("output folder not writable: exit 4") {
    test::write_file(dir + "/afile", "x");
    CHECK(test::run_cli(dir + "/in/a_120mm.jpg --calib " + dir + "/calib.toml --csv " + dir + "/afile/x.csv",
                        dir + "/wr.log") == 4);
  }
}
