#include "postproc/image/segmentation.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "postproc/errors.hpp"

namespace dd::postproc {

namespace {

constexpr int kBins = 256;
constexpr int kChromaThreshold = 50;  ///< max - min channel above this = drawn annotation on a grey image

struct Otsu {
  double threshold = 0, mean_lo = 0, mean_hi = 0, fraction_hi = 0;
};

Otsu masked_otsu(const cv::Mat& f, const cv::Mat& valid) {
  std::vector<float> vals;
  for (int r = 0; r < f.rows; ++r) {
    const float* fp = f.ptr<float>(r);
    const uchar* vp = valid.ptr<uchar>(r);
    for (int c = 0; c < f.cols; ++c)
      if (vp[c]) vals.push_back(fp[c]);
  }
  Otsu o;
  if (vals.size() < 16) return o;
  std::vector<float> sorted = vals;
  const std::size_t i1 = sorted.size() / 200, i99 = sorted.size() - 1 - sorted.size() / 200;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(i1), sorted.end());
  const double lo = sorted[i1];
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(i99), sorted.end());
  const double hi = sorted[i99];
  if (!(hi > lo)) return o;
  std::vector<double> hist(kBins, 0.0), sum(kBins, 0.0);
  for (float v : vals) {
    const int b = std::clamp(static_cast<int>((v - lo) / (hi - lo) * (kBins - 1)), 0, kBins - 1);
    hist[static_cast<std::size_t>(b)] += 1;
    sum[static_cast<std::size_t>(b)] += v;
  }
  const double n = static_cast<double>(vals.size());
  double total = 0;
  for (double s : sum) total += s;
  double w0 = 0, s0 = 0, best = -1;
  for (int b = 0; b < kBins - 1; ++b) {
    w0 += hist[static_cast<std::size_t>(b)];
    s0 += sum[static_cast<std::size_t>(b)];
    const double w1 = n - w0;
    if (w0 <= 0 || w1 <= 0) continue;
    const double m0 = s0 / w0, m1 = (total - s0) / w1;
    const double between = w0 * w1 * (m0 - m1) * (m0 - m1);
    if (between > best) {
      best = between;
      o.threshold = lo + (b + 1.0) / (kBins - 1) * (hi - lo);
      o.mean_lo = m0;
      o.mean_hi = m1;
      o.fraction_hi = w1 / n;
    }
  }
  return o;
}

cv::Mat feature_image(const cv::Mat& bgr, const SegmentOptions& opt) {
  cv::Mat gray;
  cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
  gray.convertTo(gray, CV_32F);
  cv::Mat f;
  if (opt.feature == SegmentFeature::texture) {
    const cv::Size w(opt.texture_window_px, opt.texture_window_px);
    cv::Mat mean, sq;
    cv::boxFilter(gray, mean, CV_32F, w);
    cv::boxFilter(gray.mul(gray), sq, CV_32F, w);
    cv::Mat var = sq - mean.mul(mean);
    cv::max(var, 0.0, var);
    cv::sqrt(var, f);
    f = f / (mean + 8.0f);
  } else if (opt.feature == SegmentFeature::dark) {
    f = 255.0f - gray;
  } else {
    f = gray;
  }
  if (opt.smooth_px > 1) cv::boxFilter(f, f, CV_32F, cv::Size(opt.smooth_px, opt.smooth_px));
  return f;
}

cv::Mat disc(int d) { return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(std::max(1, d), std::max(1, d))); }

}  // namespace

cv::Mat segment_material(const cv::Mat& bgr, const cv::Mat& valid, const SegmentOptions& opt,
                         const std::string& source) {
  const cv::Mat f = feature_image(bgr, opt);
  const Otsu o = masked_otsu(f, valid);
  const bool texture = opt.feature == SegmentFeature::texture;
  const bool distinct = texture ? o.mean_hi > opt.min_texture_ratio * std::max(o.mean_lo, 1e-6)
                                : o.mean_hi - o.mean_lo > opt.min_intensity_gap;
  if (!distinct || o.fraction_hi < opt.min_fraction)
    throw NoMaterialError(source, "no material found (material and background not distinguishable)");
  cv::Mat mask = (f > o.threshold) & valid;
  if (opt.open_px > 1) cv::morphologyEx(mask, mask, cv::MORPH_OPEN, disc(opt.open_px));
  if (opt.close_px > 1) cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, disc(opt.close_px));
  mask &= valid;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  cv::Mat keep = cv::Mat::zeros(mask.size(), CV_8U);
  double kept_area = 0;
  for (int i = 1; i < n; ++i) {
    const double area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (area < opt.min_area_px) continue;
    keep.setTo(255, labels == i);
    kept_area += area;
  }
  if (kept_area < opt.min_fraction * cv::countNonZero(valid))
    throw NoMaterialError(source, "no material found (only small specks)");
  return keep;
}

cv::Mat remove_colour_annotations(const cv::Mat& bgr, cv::Mat* annotation_mask) {
  std::vector<cv::Mat> ch;
  cv::split(bgr, ch);
  cv::Mat mx, mn;
  cv::max(ch[0], ch[1], mx);
  cv::max(mx, ch[2], mx);
  cv::min(ch[0], ch[1], mn);
  cv::min(mn, ch[2], mn);
  cv::Mat ann = (mx - mn) > kChromaThreshold;
  cv::dilate(ann, ann, disc(3));
  if (annotation_mask) *annotation_mask = ann.clone();
  cv::Mat img;
  bgr.convertTo(img, CV_32FC3);
  cv::Mat known;
  cv::bitwise_not(ann, known);
  known.convertTo(known, CV_32F, 1.0 / 255.0);
  for (int it = 0; it < 30 && cv::countNonZero(known < 0.5) > 0; ++it) {
    cv::Mat num, den;
    std::vector<cv::Mat> k3(3, known);
    cv::Mat known3;
    cv::merge(k3, known3);
    cv::boxFilter(img.mul(known3), num, CV_32FC3, cv::Size(5, 5), cv::Point(-1, -1), false);
    cv::boxFilter(known, den, CV_32F, cv::Size(5, 5), cv::Point(-1, -1), false);
    for (int r = 0; r < img.rows; ++r) {
      float* kp = known.ptr<float>(r);
      const float* dp = den.ptr<float>(r);
      cv::Vec3f* ip = img.ptr<cv::Vec3f>(r);
      const cv::Vec3f* np = num.ptr<cv::Vec3f>(r);
      for (int c = 0; c < img.cols; ++c) {
        if (kp[c] >= 0.5f || dp[c] < 0.5f) continue;
        ip[c] = np[c] / dp[c];
        kp[c] = 0.75f;  // filled this round; becomes known for the next
      }
    }
    cv::threshold(known, known, 0.5, 1.0, cv::THRESH_BINARY);
    cv::max(known, 0.0, known);
  }
  cv::Mat out;
  img.convertTo(out, CV_8UC3);
  return out;
}

}  // namespace dd::postproc
