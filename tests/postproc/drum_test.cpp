#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>

#include <opencv2/imgproc.hpp>

#include "postproc/errors.hpp"
#include "postproc/image/image_io.hpp"
#include "postproc/roi/surface_roi.hpp"

using namespace dd::postproc;

namespace {
// GranuDrum images (no ground-truth angle; tests/data/external/SOURCES.md). The ACCES series (GPL-3.0) is carried
// in tests/data/external/. The CoExSiST JPEGs are not redistributed: they are read from $DD_EXTERNAL_DATA (default
// ../shared/data/external beside the repository), and their checks are skipped with a warning when absent.
const std::string kCarried = std::string(DD_SOURCE_DIR) + "/tests/data/external";

std::string outside_dir() {
  const char* env = std::getenv("DD_EXTERNAL_DATA");
  return env && *env ? std::string(env) : std::string(DD_SOURCE_DIR) + "/../shared/data/external";
}

std::vector<double> series(const std::string& dir, const std::vector<std::string>& files) {
  std::vector<double> out;
  for (const auto& f : files) {
    const std::string p = dir + "/" + f;
    out.push_back(measure_drum(load_image(p), SurfaceOptions{}, p).angle_deg);
  }
  return out;
}

/// The CoExSiST images' folder, or "" after a warning that says where to put them.
std::string coexist_dir_or_warn() {
  const std::string d = outside_dir() + "/granudrum_coexist";
  if (std::filesystem::is_directory(d)) return d;
  WARN("skipped: the CoExSiST GranuDrum JPEGs are not in the repository (tests/data/external/SOURCES.md); put "
       "10rpm_avg.jpg, 30rpm_avg.jpg and 60rpm_avg.jpg in "
       << d << " or set DD_EXTERNAL_DATA to the folder that holds granudrum_coexist/");
  return "";
}
}  // namespace

TEST_CASE("GranuDrum: dynamic angle rises with rotation speed in each series", "[postproc][drum]") {
  const std::string acces_dir = kCarried + "/granudrum_acces_calibration";
  if (!std::filesystem::is_directory(acces_dir)) FAIL("GranuDrum images missing from the repository: " << acces_dir);
  const auto acces = series(acces_dir, {"gd_nature_10rpm_averaged.bmp", "gd_nature_15rpm_averaged.bmp",
                                        "gd_nature_30rpm_averaged.bmp", "gd_nature_45rpm_averaged.bmp"});
  for (std::size_t i = 1; i < acces.size(); ++i) CHECK(acces[i] > acces[i - 1] + 1.0);
  for (double a : acces) CHECK((a > 10.0 && a < 70.0));
  const std::string coexist_dir = coexist_dir_or_warn();
  if (coexist_dir.empty()) return;
  const auto coexist = series(coexist_dir, {"10rpm_avg.jpg", "30rpm_avg.jpg", "60rpm_avg.jpg"});
  for (std::size_t i = 1; i < coexist.size(); ++i) CHECK(coexist[i] > coexist[i - 1] + 1.0);
  for (double a : coexist) CHECK((a > 10.0 && a < 70.0));
}

TEST_CASE("GranuDrum: drum found wherever it is, drawn annotations do not disturb the fit", "[postproc][drum]") {
  const std::string coexist_dir = coexist_dir_or_warn();
  if (coexist_dir.empty()) return;
  const std::string p = coexist_dir + "/30rpm_avg.jpg";
  if (!std::filesystem::exists(p)) FAIL("GranuDrum image missing: " << p);
  const cv::Mat img = load_image(p);
  const SurfaceAngle base = measure_drum(img, SurfaceOptions{}, p);
  // The JPEG already carries a red drum circle and a purple surface trace; without removing them the purple
  // trace (dark in grey) sits on the surface. Extra marks: a thick green line and text across the fit window.
  cv::Mat marked = img.clone();
  const cv::Point c(static_cast<int>(base.roi.centre.x), static_cast<int>(base.roi.centre.y));
  cv::line(marked, c + cv::Point(-150, -120), c + cv::Point(150, 120), cv::Scalar(0, 255, 0), 5);
  cv::putText(marked, "45 deg?", c + cv::Point(-60, -10), cv::FONT_HERSHEY_SIMPLEX, 1.5, cv::Scalar(255, 0, 255), 4);
  const SurfaceAngle with_marks = measure_drum(marked, SurfaceOptions{}, p);
  CHECK(with_marks.angle_deg == Approx(base.angle_deg).margin(0.5));
  // Drum moved to another place in a larger frame: same angle, centre shifted by the offset.
  cv::Mat big(img.rows + 300, img.cols + 500, CV_8UC3, cv::Scalar(255, 255, 255));
  img.copyTo(big(cv::Rect(420, 170, img.cols, img.rows)));
  const SurfaceAngle moved = measure_drum(big, SurfaceOptions{}, p);
  CHECK(moved.angle_deg == Approx(base.angle_deg).margin(0.3));
  CHECK(moved.roi.centre.x == Approx(base.roi.centre.x + 420).margin(2.0));
  CHECK(moved.roi.centre.y == Approx(base.roi.centre.y + 170).margin(2.0));
  CHECK(base.roi.radius == Approx(img.cols / 2.0).epsilon(0.05));
}

TEST_CASE("ROI mode: polygon and circle regions, bad ROI strings", "[postproc][roi]") {
  // A dark wedge below a 25 deg line on a light background.
  cv::Mat img(400, 600, CV_8UC3, cv::Scalar(230, 230, 230));
  const double t = std::tan(25.0 * CV_PI / 180.0);
  std::vector<cv::Point> wedge = {{0, 399}, {0, static_cast<int>(350 - 0 * t)}, {599, static_cast<int>(350 - 599 * t)}, {599, 399}};
  cv::fillPoly(img, std::vector<std::vector<cv::Point>>{wedge}, cv::Scalar(30, 30, 30));
  const SurfaceAngle poly = measure_surface_in_roi(img, Roi::parse("poly:50,50,550,50,550,390,50,390"), SurfaceOptions{}, "wedge");
  CHECK(poly.angle_deg == Approx(25.0).margin(0.3));
  const SurfaceAngle circ = measure_surface_in_roi(img, Roi::parse("circle:300,220,150"), SurfaceOptions{}, "wedge");
  CHECK(circ.angle_deg == Approx(25.0).margin(0.5));
  CHECK_THROWS_AS(Roi::parse("circle:1,2"), InputError);
  CHECK_THROWS_AS(Roi::parse("poly:1,2,3,4"), InputError);
  CHECK_THROWS_AS(Roi::parse("square:1,2,3"), InputError);
}
