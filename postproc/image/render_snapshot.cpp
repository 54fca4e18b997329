#include "postproc/image/render_snapshot.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <opencv2/imgproc.hpp>

#include "postproc/errors.hpp"
#include "postproc/image/synthetic_photo.hpp"

namespace dd::postproc {

namespace {
constexpr double kMarginMm = 40.0;
constexpr double kDiscScale = 1.08;  ///< discs drawn slightly larger to close the gaps of the front layer
}

cv::Mat render_snapshot(const Particles& p, const ApparatusGeometry& g, const Calibration* camera,
                        cv::Size photo_size, Calibration* used, const RenderOptions& o) {
  const double s = o.mm_per_px;
  const double half_w = 500 * std::max(g.upper_width_m, g.lower_width_m) + kMarginMm;
  const double x0 = -half_w, z1 = 1000 * g.upper_height_m + kMarginMm;
  const double z0 = -1000 * g.lower_drop_m - kMarginMm;
  const cv::Size rsize(static_cast<int>(std::ceil(2 * half_w / s)), static_cast<int>(std::ceil((z1 - z0) / s)));
  cv::Mat rect(rsize, CV_8UC3);
  draw_apparatus_background(rect, g, x0, z1, s, o.seed);
  std::vector<std::size_t> order(p.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.position_m[a].y() > p.position_m[b].y(); });
  cv::RNG rng(o.seed + 11);
  cv::Mat discs = cv::Mat::zeros(rsize, CV_8U);
  cv::Mat tone(rsize, CV_8UC3, cv::Scalar(0, 0, 0));
  for (std::size_t i : order) {
    const Eigen::Vector3d& x = p.position_m[i];
    const cv::Point c(static_cast<int>(std::lround((1000 * x.x() - x0) / s)),
                      static_cast<int>(std::lround((z1 - 1000 * x.z()) / s)));
    const int r = std::max(1, static_cast<int>(std::lround(kDiscScale * 1000 * p.radius_m[i] / s)));
    const double k = rng.uniform(0.75, 1.2);
    cv::circle(tone, c, r, cv::Scalar(58 * k, 98 * k, 135 * k), cv::FILLED, cv::LINE_AA);
    cv::circle(tone, c, r, cv::Scalar(35, 60, 85), 1, cv::LINE_AA);
    cv::circle(discs, c, r, 255, cv::FILLED);
  }
  cv::Mat grain, tone_f, textured;
  sand_texture(rsize, 1.2, o.seed).convertTo(grain, CV_32FC3);
  cv::divide(grain, cv::Scalar(58, 98, 135), grain);  // unit-mean grain factor per channel
  tone.convertTo(tone_f, CV_32FC3);
  cv::multiply(tone_f, grain, tone_f);
  tone_f.convertTo(textured, CV_8UC3);
  textured.copyTo(rect, discs);
  const cv::Matx33d app_from_rect(s, 0, x0 + 0.5 * s, 0, -s, z1 - 0.5 * s, 0, 0, 1);
  if (!camera) {
    if (used) {
      std::vector<CalibrationPoint> pts;
      for (const cv::Point2d q : {cv::Point2d(0, 0), cv::Point2d(rsize.width - 1.0, 0),
                                  cv::Point2d(rsize.width - 1.0, rsize.height - 1.0), cv::Point2d(0, rsize.height - 1.0)}) {
        const cv::Vec3d m = app_from_rect * cv::Vec3d(q.x, q.y, 1);
        pts.push_back({q, {m[0], m[1]}});
      }
      *used = make_calibration(pts, "orthographic render");
      used->image_size = rsize;
      used->geometry = g;
    }
    return rect;
  }
  const cv::Size size = photo_size.width > 0 ? photo_size : camera->image_size;
  if (size.width <= 0) throw InputError(camera->source, "calibration has no image_size; give the photo size");
  cv::Mat out;
  cv::warpPerspective(rect, out, cv::Mat(camera->app_from_px.inv() * app_from_rect), size, cv::INTER_LINEAR,
                      cv::BORDER_REPLICATE);
  if (used) {
    *used = *camera;
    used->image_size = size;
  }
  return out;
}

}  // namespace dd::postproc
