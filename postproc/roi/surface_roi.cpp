#include "postproc/roi/surface_roi.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "postproc/errors.hpp"
#include "postproc/fit/line_fit.hpp"
#include "postproc/image/annotate.hpp"

namespace dd::postproc {

Roi Roi::parse(const std::string& spec, const std::string& source) {
  const auto colon = spec.find(':');
  if (colon == std::string::npos) throw InputError(source, "ROI '" + spec + "' must be circle:CX,CY,R or poly:X1,Y1,...");
  const std::string kind = spec.substr(0, colon);
  std::vector<double> v;
  std::stringstream ss(spec.substr(colon + 1));
  for (std::string tok; std::getline(ss, tok, ',');) {
    char* end = nullptr;
    const double x = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || !std::isfinite(x)) throw InputError(source, "ROI value '" + tok + "' is not a number");
    v.push_back(x);
  }
  Roi r;
  if (kind == "circle") {
    if (v.size() != 3 || !(v[2] > 0)) throw InputError(source, "circle ROI needs CX,CY,R with R > 0 (pixels)");
    r.centre = {v[0], v[1]};
    r.radius = v[2];
  } else if (kind == "poly") {
    if (v.size() < 6 || v.size() % 2) throw InputError(source, "polygon ROI needs at least 3 X,Y pairs (pixels)");
    for (std::size_t i = 0; i < v.size(); i += 2) r.polygon.emplace_back(v[i], v[i + 1]);
  } else {
    throw InputError(source, "unknown ROI kind '" + kind + "' (circle or poly)");
  }
  return r;
}

SurfaceAngle measure_surface_in_roi(const cv::Mat& bgr, const Roi& roi, const SurfaceOptions& o,
                                    const std::string& source) {
  const cv::Mat clean = o.remove_annotations ? remove_colour_annotations(bgr) : bgr;
  cv::Mat mask = cv::Mat::zeros(bgr.size(), CV_8U);
  int c0 = 0, c1 = bgr.cols - 1;
  if (roi.is_circle()) {
    cv::circle(mask, cv::Point(static_cast<int>(std::lround(roi.centre.x)), static_cast<int>(std::lround(roi.centre.y))),
               static_cast<int>(roi.radius * o.edge_fraction), 255, cv::FILLED);
    c0 = static_cast<int>(std::ceil(roi.centre.x - o.window_fraction * roi.radius));
    c1 = static_cast<int>(std::floor(roi.centre.x + o.window_fraction * roi.radius));
  } else {
    std::vector<cv::Point> poly;
    for (const auto& p : roi.polygon) poly.emplace_back(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
    cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{poly}, 255);
    const cv::Rect b = cv::boundingRect(poly);
    c0 = b.x;
    c1 = b.x + b.width - 1;
  }
  c0 = std::max(c0, 0);
  c1 = std::min(c1, bgr.cols - 1);
  if (cv::countNonZero(mask) == 0) throw InputError(source, "ROI lies outside the image");
  const cv::Mat m = segment_material(clean, mask, o.segment, source);
  SurfaceAngle out;
  out.roi = roi;
  std::vector<double> u, v;
  for (int c = c0; c <= c1; ++c) {
    for (int r = 0; r < m.rows; ++r) {
      if (!mask.at<uchar>(r, c) || !m.at<uchar>(r, c)) continue;
      int k = 0;
      while (k < o.run_px && r + k < m.rows && m.at<uchar>(r + k, c)) ++k;
      if (k < o.run_px) continue;
      if (r > 0 && !mask.at<uchar>(r - 1, c)) break;  // material up to the ROI edge: no free surface here
      u.push_back(c);
      v.push_back(r - 0.5);
      out.surface_px.emplace_back(c, r - 0.5);
      break;
    }
  }
  const LineFit f = fit_robust(u, v, 1.0);
  if (!f.ok || f.n_inliers < 5) throw NoMaterialError(source, "no free surface found in the region of interest");
  out.angle_deg = slope_angle_deg(f.slope);
  out.uncertainty_deg = slope_angle_uncertainty_deg(f.slope, f.slope_stderr);
  out.r2 = f.r2;
  out.n_points = f.n_inliers;
  out.segment_a = {f.u_min, f.slope * f.u_min + f.intercept};
  out.segment_b = {f.u_max, f.slope * f.u_max + f.intercept};
  return out;
}

SurfaceAngle measure_drum(const cv::Mat& bgr, const SurfaceOptions& o, const std::string& source) {
  const cv::Mat clean = o.remove_annotations ? remove_colour_annotations(bgr) : bgr;
  const Roi drum = find_drum(clean, source);
  SurfaceOptions inner = o;
  inner.remove_annotations = false;
  return measure_surface_in_roi(clean, drum, inner, source);
}

cv::Mat annotate_surface(const cv::Mat& bgr, const SurfaceAngle& a, const std::string& title) {
  cv::Mat out = bgr.clone();
  const double scale = std::max(0.4, out.cols / 1000.0);
  if (a.roi.is_circle()) {
    cv::circle(out, a.roi.centre, static_cast<int>(a.roi.radius), cv::Scalar(0, 200, 0), 2, cv::LINE_AA);
  } else {
    std::vector<cv::Point> poly;
    for (const auto& p : a.roi.polygon) poly.emplace_back(static_cast<int>(p.x), static_cast<int>(p.y));
    cv::polylines(out, poly, true, cv::Scalar(0, 200, 0), 2, cv::LINE_AA);
  }
  for (const auto& p : a.surface_px) cv::circle(out, p, 1, cv::Scalar(40, 40, 255), cv::FILLED);
  const cv::Point2d d = a.segment_b - a.segment_a;
  cv::line(out, a.segment_a - 0.5 * d, a.segment_b + 0.5 * d, cv::Scalar(255, 200, 40), 2, cv::LINE_AA);
  char text[96];
  std::snprintf(text, sizeof text, "%.2f +- %.2f deg (R2 %.3f, n %zu)", a.angle_deg, a.uncertainty_deg, a.r2, a.n_points);
  put_label(out, title, cv::Point(8, static_cast<int>(24 * scale)), 0.7 * scale, cv::Scalar(255, 255, 255));
  put_label(out, text, cv::Point(8, static_cast<int>(50 * scale)), 0.7 * scale, cv::Scalar(255, 200, 40));
  return out;
}

}  // namespace dd::postproc
