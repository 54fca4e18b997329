#include <catch2/catch.hpp>

#include <fstream>
#include <iterator>

#include <opencv2/imgcodecs.hpp>

#include "postproc/errors.hpp"
#include "postproc/image/image_io.hpp"
#include "postproc/image/photo_profiles.hpp"
#include "postproc/image/synthetic_photo.hpp"
#include "tests/postproc/test_helpers.hpp"

using namespace dd::postproc;

namespace {
std::string read_all(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
}  // namespace

TEST_CASE("unreadable, empty, truncated and non-image files", "[postproc][badinput]") {
  const std::string dir = test::fresh_dir("bad_images");
  CHECK_THROWS_AS(load_image(dir + "/missing.png"), IoError);
  test::write_file(dir + "/empty.png", "");
  CHECK_THROWS_WITH(load_image(dir + "/empty.png"), Catch::Contains("empty.png: empty"));
  const cv::Mat img(64, 64, CV_8UC3, cv::Scalar(10, 200, 30));
  for (const std::string ext : {".png", ".jpg", ".bmp"}) {
    cv::imwrite(dir + "/ok" + ext, img);
    const std::string bytes = read_all(dir + "/ok" + ext);
    test::write_file(dir + "/cut" + ext, bytes.substr(0, bytes.size() * 2 / 3));
    CHECK(load_image(dir + "/ok" + ext).size() == img.size());
    CHECK_THROWS_WITH(load_image(dir + "/cut" + ext), Catch::Contains("cut" + ext) && Catch::Contains("truncated"));
  }
  test::write_file(dir + "/text.jpg", "not an image at all");
  CHECK_THROWS_AS(load_image(dir + "/text.jpg"), InputError);
}

TEST_CASE("a photo without material: NoMaterialError", "[postproc][badinput]") {
  SyntheticScene sc;
  sc.shear_left_deg = sc.shear_right_deg = 0.0;  // empty upper box (tan 0 = 0 height)
  sc.heap_height_m = 0.0;
  SyntheticPhotoOptions po;
  po.loose_grains = 0;
  const SyntheticPhoto ph = render_synthetic_photo(sc, po);
  CHECK_THROWS_AS(measure_photo(ph.image, ph.calibration, sc.geometry, PhotoOptions{}, "empty-boxes.jpg"),
                  NoMaterialError);
  const cv::Mat grey(ph.image.size(), CV_8UC3, cv::Scalar(128, 128, 128));
  CHECK_THROWS_WITH(measure_photo(grey, ph.calibration, sc.geometry, PhotoOptions{}, "grey.png"),
                    Catch::Contains("grey.png") && Catch::Contains("no material"));
}

TEST_CASE("a photo of the wrong size for its calibration is rejected", "[postproc][badinput]") {
  SyntheticScene sc;
  const SyntheticPhoto ph = render_synthetic_photo(sc, SyntheticPhotoOptions{});
  const cv::Mat small(100, 100, CV_8UC3, cv::Scalar(0, 0, 0));
  CHECK_THROWS_WITH(measure_photo(small, ph.calibration, sc.geometry, PhotoOptions{}, "small.png"),
                    Catch::Contains("100x100"));
}
