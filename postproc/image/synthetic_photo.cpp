#include "postproc/image/synthetic_photo.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace dd::postproc {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRectMmPerPx = 0.45;  ///< scene is drawn at this resolution, then projected into the photo
constexpr double kFrameMarginMm = 40;  ///< photo shows this much beyond the apparatus
constexpr double kPlateMm = 15;        ///< thickness of the upper floor plates
constexpr double kCrestRoundMm = 10;   ///< heap crest rounding length

double tan_deg(double d) { return std::tan(d * kPi / 180.0); }

cv::Mat smooth_noise(cv::Size size, double sigma_px, cv::RNG& rng) {
  cv::Mat n(size, CV_32F);
  rng.fill(n, cv::RNG::NORMAL, 0.0, 1.0);
  if (sigma_px > 0.3) cv::GaussianBlur(n, n, cv::Size(0, 0), sigma_px);
  cv::Scalar mean, sd;
  cv::meanStdDev(n, mean, sd);
  return (n - mean[0]) / std::max(sd[0], 1e-9);
}

}  // namespace

double SyntheticScene::upper_surface_mm(double x) const {
  const double a = std::abs(x), half_slot = 500.0 * geometry.slot_width_m;
  if (a < half_slot || a > 500.0 * geometry.upper_width_m) return 0.0;
  const double t = tan_deg(x < 0 ? shear_left_deg : shear_right_deg);
  return std::min(1000.0 * geometry.fill_height_m, (a - half_slot) * t);
}

double SyntheticScene::heap_surface_mm(double x) const {
  const double floor = -1000.0 * geometry.lower_drop_m;
  if (heap_height_m <= 0.0) return floor;
  const double t = tan_deg(x < 0 ? aor_left_deg : aor_right_deg);
  const double soft = std::sqrt(x * x + kCrestRoundMm * kCrestRoundMm) - kCrestRoundMm;
  return floor + std::max(0.0, 1000.0 * heap_height_m - t * soft);
}

cv::Mat sand_texture(cv::Size size, double grain_px, unsigned seed) {
  cv::RNG rng(seed);
  const cv::Mat grain = smooth_noise(size, grain_px, rng);
  const cv::Mat clump = smooth_noise(size, 6.0 * grain_px, rng);
  const cv::Mat tone = 1.0 + 0.28 * grain + 0.12 * clump;
  const cv::Vec3f base(58, 98, 135);  // wet sand, BGR
  cv::Mat out(size, CV_8UC3);
  for (int r = 0; r < size.height; ++r) {
    const float* tp = tone.ptr<float>(r);
    cv::Vec3b* op = out.ptr<cv::Vec3b>(r);
    for (int c = 0; c < size.width; ++c)
      for (int k = 0; k < 3; ++k) op[c][k] = cv::saturate_cast<uchar>(base[k] * tp[c]);
  }
  return out;
}

void draw_apparatus_background(cv::Mat& img, const ApparatusGeometry& g, double x0, double z1, double s,
                               unsigned seed) {
  cv::RNG rng(seed + 101);
  const cv::Mat shade = smooth_noise(img.size(), 60.0, rng);
  for (int r = 0; r < img.rows; ++r) {
    const float* sp = shade.ptr<float>(r);
    cv::Vec3b* op = img.ptr<cv::Vec3b>(r);
    for (int c = 0; c < img.cols; ++c) {
      const uchar v = cv::saturate_cast<uchar>(200 + 8 * sp[c]);
      op[c] = cv::Vec3b(v, v, static_cast<uchar>(std::min(255, v + 4)));
    }
  }
  auto pt = [&](double x, double z) { return cv::Point(static_cast<int>(std::lround((x - x0) / s)), static_cast<int>(std::lround((z1 - z) / s))); };
  const double uw = 500 * g.upper_width_m, lw = 500 * g.lower_width_m, uh = 1000 * g.upper_height_m;
  const double hs = 500 * g.slot_width_m, fl = -1000 * g.lower_drop_m;
  const cv::Scalar plate(135, 138, 140), frame(70, 70, 72);
  cv::rectangle(img, pt(-uw - 6, 0), pt(-hs, -kPlateMm), plate, cv::FILLED);
  cv::rectangle(img, pt(hs, 0), pt(uw + 6, -kPlateMm), plate, cv::FILLED);
  const int thick = std::max(1, static_cast<int>(std::lround(3.0 / s)));
  cv::line(img, pt(-uw - 1.5, -kPlateMm), pt(-uw - 1.5, uh), frame, thick);
  cv::line(img, pt(uw + 1.5, -kPlateMm), pt(uw + 1.5, uh), frame, thick);
  cv::line(img, pt(-lw - 1.5, fl - 3), pt(-lw - 1.5, -30), frame, thick);
  cv::line(img, pt(lw + 1.5, fl - 3), pt(lw + 1.5, -30), frame, thick);
  cv::line(img, pt(-lw - 3, fl - 1.5), pt(lw + 3, fl - 1.5), frame, thick);
}

void apply_camera_effects(cv::Mat& img, const SyntheticPhotoOptions& o) {
  cv::RNG rng(o.seed + 7);
  cv::Mat f;
  img.convertTo(f, CV_32FC3);
  const int w = img.cols, h = img.rows;
  // Reflections: soft bright streaks on the Perspex.
  cv::Mat alpha = cv::Mat::zeros(img.size(), CV_32F);
  for (int i = 0; i < o.reflections; ++i) {
    const cv::Point c(rng.uniform(w / 8, 7 * w / 8), rng.uniform(h / 8, 7 * h / 8));
    const cv::Size ax(rng.uniform(w / 14, w / 6), rng.uniform(4, 10));
    cv::ellipse(alpha, c, ax, rng.uniform(-60.0, 60.0), 0, 360, cv::Scalar(0.5), cv::FILLED);
  }
  cv::GaussianBlur(alpha, alpha, cv::Size(0, 0), 4.0);
  // Uneven light: a tilted ramp plus vignetting.
  const double gx = rng.uniform(-1.0, 1.0), gy = rng.uniform(-1.0, 1.0);
  for (int r = 0; r < h; ++r) {
    cv::Vec3f* p = f.ptr<cv::Vec3f>(r);
    const float* a = alpha.ptr<float>(r);
    for (int c = 0; c < w; ++c) {
      const double u = 2.0 * c / w - 1.0, v = 2.0 * r / h - 1.0;
      const double ramp = 0.5 + 0.25 * (gx * u + gy * v);
      const double vig = 0.5 * (u * u + v * v) / 2.0;
      const double light = 1.0 - o.illumination * std::clamp(0.7 * ramp + 0.6 * vig, 0.0, 1.0);
      p[c] = p[c] * static_cast<float>(light) * (1.0f - a[c]) + cv::Vec3f(250, 250, 250) * a[c];
    }
  }
  if (o.blur_sigma_px > 0) cv::GaussianBlur(f, f, cv::Size(0, 0), o.blur_sigma_px);
  cv::Mat noise(f.size(), CV_32FC3);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, o.noise_sigma);
  f += noise;
  f.convertTo(img, CV_8UC3);
  if (o.jpeg_quality > 0) {
    std::vector<uchar> buf;
    cv::imencode(".jpg", img, buf, {cv::IMWRITE_JPEG_QUALITY, o.jpeg_quality});
    img = cv::imdecode(buf, cv::IMREAD_COLOR);
  }
}

SyntheticPhoto render_synthetic_photo(const SyntheticScene& sc, const SyntheticPhotoOptions& o) {
  const ApparatusGeometry& g = sc.geometry;
  const double s = kRectMmPerPx;
  const double half_w = 500 * std::max(g.upper_width_m, g.lower_width_m) + kFrameMarginMm;
  const double x0 = -half_w, z1 = 1000 * g.upper_height_m + kFrameMarginMm;
  const double z0 = -1000 * g.lower_drop_m - kFrameMarginMm;
  const cv::Size rsize(static_cast<int>(std::ceil(2 * half_w / s)), static_cast<int>(std::ceil((z1 - z0) / s)));
  cv::Mat rect(rsize, CV_8UC3);
  draw_apparatus_background(rect, g, x0, z1, s, o.seed);
  const cv::Mat sand = sand_texture(rsize, 1.6, o.seed);
  const double uw = 500 * g.upper_width_m, lw = 500 * g.lower_width_m, fl = -1000 * g.lower_drop_m;
  cv::Mat mat_mask = cv::Mat::zeros(rsize, CV_8U);
  for (int r = 0; r < rsize.height; ++r) {
    const double z = z1 - (r + 0.5) * s;
    uchar* mp = mat_mask.ptr<uchar>(r);
    for (int c = 0; c < rsize.width; ++c) {
      const double x = x0 + (c + 0.5) * s;
      const bool upper = z >= 0 && std::abs(x) <= uw && z <= sc.upper_surface_mm(x) && sc.upper_surface_mm(x) > 0;
      const bool lower = z >= fl && z < -kPlateMm && std::abs(x) <= lw && z <= sc.heap_surface_mm(x);
      mp[c] = (upper || lower) ? 255 : 0;
    }
  }
  // Loose grains: small clumps on the empty floor and stuck to the walls.
  cv::RNG rng(o.seed + 3);
  for (int i = 0; i < o.loose_grains; ++i) {
    const double x = rng.uniform(-lw + 10, lw - 10);
    const double z = i % 2 ? rng.uniform(fl + 20, -40.0) : rng.uniform(10.0, 1000 * g.upper_height_m - 10);
    const int rad = static_cast<int>(std::lround(rng.uniform(0.6, 1.4) / s));
    cv::circle(mat_mask, cv::Point(static_cast<int>((x - x0) / s), static_cast<int>((z1 - z) / s)), rad, 255, cv::FILLED);
  }
  sand.copyTo(rect, mat_mask);
  // Keystone perspective: the apparatus rectangle maps to a trapezoid filling the photo.
  const double inset = 0.5 * o.perspective * o.width_px;
  const std::vector<cv::Point2f> app = {{static_cast<float>(x0), static_cast<float>(z1)},
                                        {static_cast<float>(half_w), static_cast<float>(z1)},
                                        {static_cast<float>(half_w), static_cast<float>(z0)},
                                        {static_cast<float>(x0), static_cast<float>(z0)}};
  const std::vector<cv::Point2f> pix = {{static_cast<float>(inset), 0.0f},
                                        {static_cast<float>(o.width_px - 1 - inset), 0.0f},
                                        {static_cast<float>(o.width_px - 1), static_cast<float>(o.height_px - 1)},
                                        {0.0f, static_cast<float>(o.height_px - 1)}};
  const cv::Matx33d px_from_app(cv::getPerspectiveTransform(app, pix));
  const cv::Matx33d app_from_rect(s, 0, x0 + 0.5 * s, 0, -s, z1 - 0.5 * s, 0, 0, 1);
  SyntheticPhoto out;
  cv::GaussianBlur(rect, rect, cv::Size(0, 0), 0.6);
  cv::warpPerspective(rect, out.image, cv::Mat(px_from_app * app_from_rect), cv::Size(o.width_px, o.height_px),
                      cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  apply_camera_effects(out.image, o);
  std::vector<CalibrationPoint> pts;
  auto add = [&](double x, double z) {
    const cv::Vec3d q = px_from_app * cv::Vec3d(x, z, 1.0);
    pts.push_back({{q[0] / q[2], q[1] / q[2]}, {x, z}});
  };
  const double uh = 1000 * g.upper_height_m;
  add(-uw, uh), add(uw, uh), add(uw, 0), add(-uw, 0);
  add(-lw, -30), add(lw, -30), add(lw, fl), add(-lw, fl);
  out.calibration = make_calibration(pts, "synthetic");
  out.calibration.image_size = out.image.size();
  out.calibration.geometry = g;
  return out;
}

}  // namespace dd::postproc
