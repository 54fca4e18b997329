#include "postproc/image/photo_profiles.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "postproc/errors.hpp"

namespace dd::postproc {

namespace {

constexpr double kMarginMm = 20.0;  ///< rectified view extends this far beyond the apparatus

int col_of(const RectifiedView& v, double x_mm) { return static_cast<int>(std::floor((x_mm - v.x0_mm) / v.mm_per_px)); }
int row_of(const RectifiedView& v, double z_mm) { return static_cast<int>(std::floor((v.z1_mm - z_mm) / v.mm_per_px)); }

bool solid(const cv::Mat& m, int r, int c) { return r >= 0 && c >= 0 && r < m.rows && c < m.cols && m.at<uchar>(r, c); }

/// First row from r0 downwards (to r1) that starts a run of `run` material pixels; -1 if none.
int first_down(const cv::Mat& m, int c, int r0, int r1, int run) {
  for (int r = r0; r <= r1; ++r) {
    if (!solid(m, r, c)) continue;
    int k = 0;
    while (k < run && r + k <= r1 && solid(m, r + k, c)) ++k;
    if (k >= run || r + k > r1) return r;
    r += k;
  }
  return -1;
}

/// First column from c0 stepping `dir` (to c1 inclusive) that starts a run of material; -1 if none.
int first_across(const cv::Mat& m, int r, int c0, int c1, int dir, int run) {
  for (int c = c0; dir > 0 ? c <= c1 : c >= c1; c += dir) {
    if (!solid(m, r, c)) continue;
    int k = 0;
    while (k < run && solid(m, r, c + dir * k)) ++k;
    if (k >= run) return c;
    c += dir * k;
  }
  return -1;
}

}  // namespace

RectifiedView rectify_photo(const cv::Mat& photo, const Calibration& cal, const ApparatusGeometry& g,
                            const PhotoOptions& opt) {
  RectifiedView v;
  v.mm_per_px = opt.mm_per_px;
  const double half_w = 500.0 * std::max(g.upper_width_m, g.lower_width_m) + kMarginMm;
  v.x0_mm = -half_w;
  v.z1_mm = 1000.0 * g.upper_height_m + kMarginMm;
  const double z0 = -1000.0 * g.lower_drop_m - kMarginMm;
  const int cols = static_cast<int>(std::ceil(2 * half_w / v.mm_per_px));
  const int rows = static_cast<int>(std::ceil((v.z1_mm - z0) / v.mm_per_px));
  const double s = v.mm_per_px;
  const cv::Matx33d app_from_rect(s, 0, v.x0_mm + 0.5 * s, 0, -s, v.z1_mm - 0.5 * s, 0, 0, 1);
  const cv::Matx33d px_from_rect = cal.app_from_px.inv() * app_from_rect;
  cv::warpPerspective(photo, v.image, cv::Mat(px_from_rect), cv::Size(cols, rows),
                      cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT, cv::Scalar(0, 0, 0));
  cv::Mat inside(photo.size(), CV_8U, cv::Scalar(255)), inside_rect;
  cv::warpPerspective(inside, inside_rect, cv::Mat(px_from_rect), cv::Size(cols, rows),
                      cv::INTER_NEAREST | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT, cv::Scalar(0));
  v.valid = cv::Mat::zeros(rows, cols, CV_8U);
  const double m = opt.wall_margin_mm;
  auto box = [&](double xa, double xb, double za, double zb) {
    const int c0 = std::max(0, col_of(v, xa)), c1 = std::min(cols - 1, col_of(v, xb));
    const int r0 = std::max(0, row_of(v, zb)), r1 = std::min(rows - 1, row_of(v, za));
    if (c1 > c0 && r1 > r0) v.valid(cv::Rect(c0, r0, c1 - c0 + 1, r1 - r0 + 1)).setTo(255);
  };
  const double uw = 500.0 * g.upper_width_m, lw = 500.0 * g.lower_width_m;
  box(-uw + m, uw - m, m, 1000.0 * g.upper_height_m - m);
  box(-lw + m, lw - m, -1000.0 * g.lower_drop_m + m, opt.lower_scan_top_mm);
  v.valid &= inside_rect;
  return v;
}

PhotoMeasurement measure_photo(const cv::Mat& photo, const Calibration& cal, const ApparatusGeometry& g,
                               const PhotoOptions& opt, const std::string& source) {
  if (cal.image_size.width > 0 && cal.image_size != photo.size())
    throw InputError(source, "photo is " + std::to_string(photo.cols) + "x" + std::to_string(photo.rows) +
                                 " px but the calibration " + cal.source + " is for " +
                                 std::to_string(cal.image_size.width) + "x" + std::to_string(cal.image_size.height));
  PhotoMeasurement out;
  RectifiedView& v = out.view;
  v = rectify_photo(photo, cal, g, opt);
  v.material = segment_material(v.image, v.valid, opt.segment, source);
  const cv::Mat& m = v.material;
  const int run = std::max(1, static_cast<int>(std::lround(opt.run_mm / v.mm_per_px)));
  const double mg = opt.wall_margin_mm;
  const double uw = 500.0 * g.upper_width_m, lw = 500.0 * g.lower_width_m, uh = 1000.0 * g.upper_height_m;
  const double floor_mm = -1000.0 * g.lower_drop_m;
  DrawdownProfiles& p = out.profiles;
  p.resolution_m = 1e-3 * v.mm_per_px;
  // Upper box: surface height per column.
  const int r_top = row_of(v, uh - mg), r_floor = row_of(v, mg);
  for (int c = col_of(v, -uw + mg); c <= col_of(v, uw - mg); ++c) {
    const int r = first_down(m, c, r_top, r_floor, run);
    if (r < 0) continue;
    const cv::Point2d q = v.to_mm(c, r - 0.5);
    p.upper_tops.emplace_back(1e-3 * q.x, 1e-3 * q.y);
  }
  // Upper box: crater walls per row, scanning outwards from the slot centre.
  const int c_mid = col_of(v, 0.0);
  for (int r = r_top; r <= r_floor; ++r) {
    const int cl = first_across(m, r, c_mid, col_of(v, -uw + mg), -1, run);
    const int cr = first_across(m, r, c_mid + 1, col_of(v, uw - mg), +1, run);
    if (cl >= 0) {
      const cv::Point2d q = v.to_mm(cl + 0.5, r);
      p.crater_left.emplace_back(1e-3 * q.x, 1e-3 * q.y);
    }
    if (cr >= 0) {
      const cv::Point2d q = v.to_mm(cr - 0.5, r);
      p.crater_right.emplace_back(1e-3 * q.x, 1e-3 * q.y);
    }
  }
  // Lower box: heap height per column; an empty column is the floor.
  const int r_low_top = row_of(v, opt.lower_scan_top_mm), r_low_floor = row_of(v, floor_mm + mg);
  for (int c = col_of(v, -lw + mg); c <= col_of(v, lw - mg); ++c) {
    if (c < 0 || c >= m.cols || !v.valid.at<uchar>(std::clamp(r_low_floor, 0, m.rows - 1), c)) continue;
    const int r = first_down(m, c, r_low_top, r_low_floor, run);
    const double z = r < 0 ? floor_mm : v.to_mm(c, r - 0.5).y;
    p.heap.emplace_back(1e-3 * v.to_mm(c, 0).x, 1e-3 * z);
  }
  out.angles = fit_drawdown(p, g, opt.fit);
  return out;
}

}  // namespace dd::postproc
