#include <cmath>

#include <opencv2/imgproc.hpp>

#include "postproc/errors.hpp"
#include "postproc/roi/surface_roi.hpp"

namespace dd::postproc {

namespace {

constexpr int kRansacIterations = 600;
constexpr double kMinInlierFraction = 0.3;

bool circle_through(const cv::Point2d& a, const cv::Point2d& b, const cv::Point2d& c, cv::Point2d& centre, double& r) {
  const double d = 2 * (a.x * (b.y - c.y) + b.x * (c.y - a.y) + c.x * (a.y - b.y));
  if (std::abs(d) < 1e-9) return false;
  const double a2 = a.dot(a), b2 = b.dot(b), c2 = c.dot(c);
  centre = {(a2 * (b.y - c.y) + b2 * (c.y - a.y) + c2 * (a.y - b.y)) / d,
            (a2 * (c.x - b.x) + b2 * (a.x - c.x) + c2 * (b.x - a.x)) / d};
  r = cv::norm(a - centre);
  return true;
}

/// Algebraic (Kasa) circle fit: x^2 + y^2 + D x + E y + F = 0 by least squares.
bool fit_circle(const std::vector<cv::Point2d>& pts, cv::Point2d& centre, double& r) {
  cv::Mat A(static_cast<int>(pts.size()), 3, CV_64F), b(static_cast<int>(pts.size()), 1, CV_64F);
  for (int i = 0; i < A.rows; ++i) {
    const cv::Point2d& p = pts[static_cast<std::size_t>(i)];
    A.at<double>(i, 0) = p.x;
    A.at<double>(i, 1) = p.y;
    A.at<double>(i, 2) = 1;
    b.at<double>(i) = -(p.x * p.x + p.y * p.y);
  }
  cv::Mat x;
  if (!cv::solve(A, b, x, cv::DECOMP_SVD)) return false;
  centre = {-x.at<double>(0) / 2, -x.at<double>(1) / 2};
  const double rr = centre.dot(centre) - x.at<double>(2);
  if (rr <= 0) return false;
  r = std::sqrt(rr);
  return true;
}

}  // namespace

Roi find_drum(const cv::Mat& bgr, const std::string& source) {
  cv::Mat gray, dark;
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  cv::threshold(gray, dark, 0, 255, cv::THRESH_BINARY_INV | cv::THRESH_OTSU);
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(dark, labels, stats, centroids, 8, CV_32S);
  int best = -1;
  for (int i = 1; i < n; ++i)
    if (best < 0 || stats.at<int>(i, cv::CC_STAT_AREA) > stats.at<int>(best, cv::CC_STAT_AREA)) best = i;
  if (best < 0) throw InputError(source, "no drum found: no dark material region");
  const cv::Mat blob = labels == best;
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(blob, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  std::vector<cv::Point2d> pts;
  for (const auto& c : contours)
    for (const auto& p : c) pts.emplace_back(p.x, p.y);
  const double extent = std::max(stats.at<int>(best, cv::CC_STAT_WIDTH), stats.at<int>(best, cv::CC_STAT_HEIGHT));
  if (pts.size() < 20 || extent < 20) throw InputError(source, "no drum found: dark region too small");
  cv::RNG rng(12345);
  std::size_t best_count = 0;
  cv::Point2d best_c;
  double best_r = 0;
  for (int it = 0; it < kRansacIterations; ++it) {
    cv::Point2d c;
    double r;
    const auto& a = pts[static_cast<std::size_t>(rng.uniform(0, static_cast<int>(pts.size())))];
    const auto& b = pts[static_cast<std::size_t>(rng.uniform(0, static_cast<int>(pts.size())))];
    const auto& d = pts[static_cast<std::size_t>(rng.uniform(0, static_cast<int>(pts.size())))];
    if (!circle_through(a, b, d, c, r) || r < 0.45 * extent || r > 1.5 * extent) continue;
    const double tol = std::max(1.5, 0.005 * r);
    std::size_t count = 0;
    for (const auto& p : pts) count += std::abs(cv::norm(p - c) - r) < tol;
    if (count > best_count) {
      best_count = count;
      best_c = c;
      best_r = r;
    }
  }
  if (best_count < kMinInlierFraction * pts.size()) throw InputError(source, "no drum found: no circular outline");
  std::vector<cv::Point2d> in;
  const double tol = std::max(1.5, 0.005 * best_r);
  for (const auto& p : pts)
    if (std::abs(cv::norm(p - best_c) - best_r) < tol) in.push_back(p);
  Roi roi;
  if (!fit_circle(in, roi.centre, roi.radius)) {
    roi.centre = best_c;
    roi.radius = best_r;
  }
  return roi;
}

}  // namespace dd::postproc
