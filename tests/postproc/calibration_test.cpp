#include <catch2/catch.hpp>

#include "postproc/errors.hpp"
#include "postproc/image/calibration.hpp"
#include "tests/postproc/test_helpers.hpp"

using namespace dd::postproc;

namespace {
std::string points_toml(const std::vector<std::array<double, 4>>& pts) {
  std::string s = "image_size = [800, 600]\n";
  for (const auto& p : pts)
    s += "[[points]]\npixel = [" + std::to_string(p[0]) + ", " + std::to_string(p[1]) + "]\napparatus_mm = [" +
         std::to_string(p[2]) + ", " + std::to_string(p[3]) + "]\n";
  return s;
}
}  // namespace

TEST_CASE("calibration maps reference points both ways", "[postproc][calib]") {
  const std::string dir = test::fresh_dir("calib_ok");
  // 2 px per mm, origin at pixel (400, 500), z up.
  test::write_file(dir + "/c.toml", points_toml({{200, 500, -100, 0}, {600, 500, 100, 0}, {600, 100, 100, 200},
                                                 {200, 100, -100, 200}, {400, 300, 0, 100}}));
  const Calibration c = load_calibration(dir + "/c.toml");
  CHECK(c.image_size == cv::Size(800, 600));
  const cv::Point2d mm = c.to_apparatus_mm({500, 400});
  CHECK(mm.x == Approx(50).margin(1e-6));
  CHECK(mm.y == Approx(50).margin(1e-6));
  const cv::Point2d px = c.to_pixel({-50, 150});
  CHECK(px.x == Approx(300).margin(1e-6));
  CHECK(px.y == Approx(200).margin(1e-6));
  CHECK(c.rms_error_px < 1e-6);
  save_calibration(dir + "/again.toml", c);
  CHECK(load_calibration(dir + "/again.toml").to_pixel({-50, 150}).x == Approx(300).margin(1e-6));
}

TEST_CASE("bad calibration files: missing, too few, duplicate, collinear points", "[postproc][calib]") {
  const std::string dir = test::fresh_dir("calib_bad");
  CHECK_THROWS_AS(load_calibration(dir + "/none.toml"), IoError);
  test::write_file(dir + "/nopoints.toml", "image_size = [1, 2]\n");
  CHECK_THROWS_WITH(load_calibration(dir + "/nopoints.toml"), Catch::Contains("nopoints.toml") && Catch::Contains("points"));
  test::write_file(dir + "/three.toml", points_toml({{0, 0, 0, 0}, {10, 0, 10, 0}, {0, 10, 0, 10}}));
  CHECK_THROWS_WITH(load_calibration(dir + "/three.toml"), Catch::Contains("at least 4"));
  test::write_file(dir + "/dup.toml", points_toml({{0, 0, 0, 0}, {10, 0, 10, 0}, {0, 10, 0, 10}, {0, 10, 0, 10}}));
  CHECK_THROWS_WITH(load_calibration(dir + "/dup.toml"), Catch::Contains("duplicates"));
  test::write_file(dir + "/line.toml", points_toml({{0, 0, 0, 0}, {10, 10, 10, 10}, {20, 20, 20, 20}, {30, 30, 30, 30}, {5, 6, 5, 6}}));
  CHECK_THROWS_WITH(load_calibration(dir + "/line.toml"), Catch::Contains("degenerate"));
  test::write_file(dir + "/badkey.toml", "[[points]]\npixel = [1, 2]\n");
  CHECK_THROWS_WITH(load_calibration(dir + "/badkey.toml"), Catch::Contains("apparatus_mm"));
  test::write_file(dir + "/syntax.toml", "[[points]\n");
  CHECK_THROWS_AS(load_calibration(dir + "/syntax.toml"), InputError);
}
