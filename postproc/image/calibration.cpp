#include "postproc/image/calibration.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include <opencv2/calib3d.hpp>
#include <toml++/toml.h>

#include "postproc/errors.hpp"
#include "postproc/io/atomic_write.hpp"
#include "solver/core/errors.hpp"
#include "solver/io/safe_file.hpp"

namespace dd::postproc {

namespace {

constexpr std::size_t kMinPoints = 4;
constexpr double kDuplicatePx = 0.5;
constexpr double kDuplicateMm = 0.05;
constexpr double kMinSine = 0.02;      ///< triples with a smaller angle sine count as collinear
constexpr double kMaxRmsPx = 5.0;      ///< reference points that disagree more than this are rejected

cv::Point2d apply(const cv::Matx33d& h, const cv::Point2d& p) {
  const cv::Vec3d q = h * cv::Vec3d(p.x, p.y, 1.0);
  return {q[0] / q[2], q[1] / q[2]};
}

bool collinear(const cv::Point2d& a, const cv::Point2d& b, const cv::Point2d& c) {
  const cv::Point2d u = b - a, v = c - a;
  const double cross = std::abs(u.x * v.y - u.y * v.x);
  const double scale = std::max({cv::norm(u) * cv::norm(v), cv::norm(c - b) * cv::norm(u), 1e-12});
  return cross / scale < kMinSine;
}

/// True if some 4 points have no 3 collinear, in both pixel and apparatus coordinates.
bool has_general_quadruple(const std::vector<CalibrationPoint>& p) {
  const std::size_t n = std::min<std::size_t>(p.size(), 24);
  auto ok3 = [&](std::size_t i, std::size_t j, std::size_t k) {
    return !collinear(p[i].pixel, p[j].pixel, p[k].pixel) &&
           !collinear(p[i].apparatus_mm, p[j].apparatus_mm, p[k].apparatus_mm);
  };
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = a + 1; b < n; ++b)
      for (std::size_t c = b + 1; c < n; ++c) {
        if (!ok3(a, b, c)) continue;
        for (std::size_t d = c + 1; d < n; ++d)
          if (ok3(a, b, d) && ok3(a, c, d) && ok3(b, c, d)) return true;
      }
  return false;
}

std::optional<cv::Point2d> read_pair(const toml::node* n) {
  const toml::array* a = n ? n->as_array() : nullptr;
  if (!a || a->size() != 2) return std::nullopt;
  const auto x = (*a)[0].value<double>(), y = (*a)[1].value<double>();
  if (!x || !y || !std::isfinite(*x) || !std::isfinite(*y)) return std::nullopt;
  return cv::Point2d(*x, *y);
}

}  // namespace

cv::Point2d Calibration::to_apparatus_mm(const cv::Point2d& px) const { return apply(app_from_px, px); }
cv::Point2d Calibration::to_pixel(const cv::Point2d& mm) const { return apply(app_from_px.inv(), mm); }

Calibration make_calibration(std::vector<CalibrationPoint> points, const std::string& source) {
  if (points.size() < kMinPoints)
    throw InputError(source, "calibration needs at least 4 reference points, has " + std::to_string(points.size()));
  for (std::size_t i = 0; i < points.size(); ++i)
    for (std::size_t j = i + 1; j < points.size(); ++j) {
      if (cv::norm(points[i].pixel - points[j].pixel) < kDuplicatePx ||
          cv::norm(points[i].apparatus_mm - points[j].apparatus_mm) < kDuplicateMm)
        throw InputError(source, "calibration points " + std::to_string(i + 1) + " and " + std::to_string(j + 1) +
                                     " are duplicates");
    }
  if (!has_general_quadruple(points))
    throw InputError(source, "calibration points are degenerate: no four of them without three on a line");
  std::vector<cv::Point2d> px, mm;
  for (const auto& p : points) {
    px.push_back(p.pixel);
    mm.push_back(p.apparatus_mm);
  }
  cv::Mat h = cv::findHomography(px, mm, 0);
  if (h.empty() || h.rows != 3 || h.cols != 3) throw InputError(source, "calibration homography cannot be computed");
  Calibration c;
  c.points = std::move(points);
  c.source = source;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) c.app_from_px(r, k) = h.at<double>(r, k);
  double sse = 0;
  for (const auto& p : c.points) {
    const cv::Point2d back = c.to_pixel(p.apparatus_mm);
    sse += (back.x - p.pixel.x) * (back.x - p.pixel.x) + (back.y - p.pixel.y) * (back.y - p.pixel.y);
  }
  c.rms_error_px = std::sqrt(sse / static_cast<double>(c.points.size()));
  if (!(c.rms_error_px < kMaxRmsPx)) {
    std::ostringstream s;
    s << "calibration points are inconsistent: rms reprojection error " << c.rms_error_px << " px (max " << kMaxRmsPx
      << ")";
    throw InputError(source, s.str());
  }
  return c;
}

Calibration load_calibration(const std::string& path) {
  if (!std::ifstream(path)) throw IoError(path, "cannot open calibration file");
  toml::table tbl;
  try {
    tbl = toml::parse(dd::io::read_input_file(path, std::uint64_t{1} << 24, "calibration file"), path);
  } catch (const dd::IoError& e) {
    throw as_postproc_io_error(path, e);
  } catch (const dd::ConfigError& e) {  // not a regular file, too large
    throw InputError(path, as_postproc_io_error(path, e).problem());
  } catch (const toml::parse_error& e) {
    throw InputError(path, std::string(e.description()), static_cast<long>(e.source().begin.line));
  }
  const toml::array* pts = tbl["points"].as_array();
  if (!pts) throw InputError(path, "missing [[points]] (reference points with pixel and apparatus_mm)");
  std::vector<CalibrationPoint> points;
  for (std::size_t i = 0; i < pts->size(); ++i) {
    const toml::table* t = (*pts)[i].as_table();
    const long line = static_cast<long>((*pts)[i].source().begin.line);
    if (!t) throw InputError(path, "points entry " + std::to_string(i + 1) + " is not a table", line);
    const auto px = read_pair(t->get("pixel"));
    const auto mm = read_pair(t->get("apparatus_mm"));
    if (!px) throw InputError(path, "point " + std::to_string(i + 1) + ": missing or bad pixel = [col, row]", line);
    if (!mm) throw InputError(path, "point " + std::to_string(i + 1) + ": missing or bad apparatus_mm = [x, z]", line);
    points.push_back({*px, *mm});
  }
  Calibration c = make_calibration(std::move(points), path);
  if (const auto size = read_pair(tbl.get("image_size"))) c.image_size = cv::Size(static_cast<int>(size->x), static_cast<int>(size->y));
  if (const toml::table* app = tbl["apparatus"].as_table()) {
    ApparatusGeometry g;
    struct Key {
      const char* name;
      double ApparatusGeometry::*member;
    };
    const Key keys[] = {{"upper_width_m", &ApparatusGeometry::upper_width_m},
                        {"upper_depth_m", &ApparatusGeometry::upper_depth_m},
                        {"upper_height_m", &ApparatusGeometry::upper_height_m},
                        {"fill_height_m", &ApparatusGeometry::fill_height_m},
                        {"slot_width_m", &ApparatusGeometry::slot_width_m},
                        {"lower_width_m", &ApparatusGeometry::lower_width_m},
                        {"lower_depth_m", &ApparatusGeometry::lower_depth_m},
                        {"lower_drop_m", &ApparatusGeometry::lower_drop_m}};
    for (const auto& k : keys) {
      const toml::node* n = app->get(k.name);
      if (!n) continue;
      const auto v = n->value<double>();
      if (!v || !(*v > 0.0))
        throw InputError(path, std::string("[apparatus] ") + k.name + " must be a number > 0 (m)",
                         static_cast<long>(n->source().begin.line));
      g.*k.member = *v;
    }
    c.geometry = g;
  }
  return c;
}

void save_calibration(const std::string& path, const Calibration& c) { write_text_atomic(path, calibration_text(c)); }

std::string calibration_text(const Calibration& c) {
  std::ostringstream s;
  s.precision(10);
  s << "# dem-angles calibration: reference points on the front plane (docs/angles.md)\n";
  if (c.image_size.width > 0) s << "image_size = [" << c.image_size.width << ", " << c.image_size.height << "]\n";
  for (const auto& p : c.points) {
    s << "\n[[points]]\npixel = [" << p.pixel.x << ", " << p.pixel.y << "]\napparatus_mm = [" << p.apparatus_mm.x
      << ", " << p.apparatus_mm.y << "]\n";
  }
  if (c.geometry) {
    const ApparatusGeometry& g = *c.geometry;
    s << "\n[apparatus]\nupper_width_m = " << g.upper_width_m << "\nupper_depth_m = " << g.upper_depth_m
      << "\nupper_height_m = " << g.upper_height_m << "\nfill_height_m = " << g.fill_height_m
      << "\nslot_width_m = " << g.slot_width_m << "\nlower_width_m = " << g.lower_width_m
      << "\nlower_depth_m = " << g.lower_depth_m << "\nlower_drop_m = " << g.lower_drop_m << "\n";
  }
  return s.str();
}

}  // namespace dd::postproc
