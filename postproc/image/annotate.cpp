#include "postproc/image/annotate.hpp"

#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>

namespace dd::postproc {

namespace {
const cv::Scalar kShear(60, 220, 255), kAor(255, 200, 40), kPoints(40, 40, 255);
}

void put_label(cv::Mat& img, const std::string& text, cv::Point at, double scale, const cv::Scalar& colour) {
  const int t = std::max(1, static_cast<int>(std::lround(2 * scale)));
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), t + 3, cv::LINE_AA);
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, t, cv::LINE_AA);
}

cv::Mat annotate_drawdown(const cv::Mat& photo, const Calibration& cal, const DrawdownAngles& angles,
                          const std::string& title) {
  cv::Mat out = photo.clone();
  const double scale = std::max(0.5, out.cols / 1000.0);
  auto px = [&](const Eigen::Vector2d& m) {
    const cv::Point2d p = cal.to_pixel({1000.0 * m.x(), 1000.0 * m.y()});
    return cv::Point(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
  };
  int label_row = 0;
  for (const SideAngle& a : angles.sides) {
    const cv::Scalar colour = a.quantity == Quantity::shear ? kShear : kAor;
    for (const auto& p : a.fitted_points_m) cv::circle(out, px(p), std::max(1, static_cast<int>(2 * scale)), kPoints, cv::FILLED);
    char text[96];
    const char* q = a.quantity == Quantity::shear ? "shear" : "AOR";
    const char s = a.side == Side::left ? 'L' : 'R';
    if (a.valid()) {
      std::snprintf(text, sizeof text, "%s %c %.1f +- %.2f deg%s%s", q, s, a.angle_deg, a.uncertainty_deg,
                    a.flag.empty() ? "" : " ", a.flag.c_str());
      if (a.n_points > 0) {
        const Eigen::Vector2d d = a.segment_b_m - a.segment_a_m;
        cv::line(out, px(a.segment_a_m - 0.15 * d), px(a.segment_b_m + 0.15 * d), colour,
                 std::max(2, static_cast<int>(3 * scale)), cv::LINE_AA);
      }
    } else {
      std::snprintf(text, sizeof text, "%s %c n/a (%s)", q, s, a.flag.c_str());
    }
    const int x = a.side == Side::left ? static_cast<int>(10 * scale) : out.cols / 2 + static_cast<int>(10 * scale);
    const int y = static_cast<int>((a.quantity == Quantity::shear ? 60 : 92) * scale);
    put_label(out, text, cv::Point(x, y), 0.75 * scale, colour);
    ++label_row;
  }
  put_label(out, title, cv::Point(static_cast<int>(10 * scale), static_cast<int>(30 * scale)), 0.9 * scale,
            cv::Scalar(255, 255, 255));
  return out;
}

cv::Mat side_by_side(const cv::Mat& left, const std::string& lt, const cv::Mat& right, const std::string& rt) {
  const int h = std::max(left.rows, right.rows);
  cv::Mat l, r;
  cv::resize(left, l, cv::Size(static_cast<int>(std::lround(left.cols * double(h) / left.rows)), h));
  cv::resize(right, r, cv::Size(static_cast<int>(std::lround(right.cols * double(h) / right.rows)), h));
  const int band = std::max(30, h / 20);
  cv::Mat out(h + band, l.cols + r.cols + 10, CV_8UC3, cv::Scalar(255, 255, 255));
  l.copyTo(out(cv::Rect(0, band, l.cols, h)));
  r.copyTo(out(cv::Rect(l.cols + 10, band, r.cols, h)));
  const double s = band / 40.0;
  cv::putText(out, lt, cv::Point(10, band - 8), cv::FONT_HERSHEY_SIMPLEX, s, cv::Scalar(0, 0, 0), 2, cv::LINE_AA);
  cv::putText(out, rt, cv::Point(l.cols + 20, band - 8), cv::FONT_HERSHEY_SIMPLEX, s, cv::Scalar(0, 0, 0), 2,
              cv::LINE_AA);
  return out;
}

}  // namespace dd::postproc
