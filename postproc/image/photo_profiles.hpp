#pragma once
/// Draw-down angles from a photo: rectify into apparatus coordinates with the calibration homography, segment,
/// extract the surface per column (heights) and per row (crater walls) inside each box, then drawdown_fit.
#include <string>

#include <opencv2/core.hpp>

#include "postproc/drawdown/drawdown_fit.hpp"
#include "postproc/image/calibration.hpp"
#include "postproc/image/segmentation.hpp"

namespace dd::postproc {

struct PhotoOptions {
  double mm_per_px = 0.5;           ///< resolution of the rectified image
  double wall_margin_mm = 5.0;      ///< analysis stays this far inside walls and floors (frames, glue lines)
  double lower_scan_top_mm = -25.0; ///< lower box is scanned from this z down (below the upper floor plate)
  double run_mm = 3.0;              ///< a surface pixel needs this much material behind it (loose grains)
  SegmentOptions segment;           ///< window sizes are in rectified pixels
  FitOptions fit;
};

/// The rectified view: pixel (col,row) centre is x = x0_mm + (col + 0.5) s, z = z1_mm - (row + 0.5) s.
struct RectifiedView {
  cv::Mat image;  ///< BGR
  cv::Mat valid;  ///< 255 = inside a box's analysis region
  cv::Mat material;
  double mm_per_px = 0.5;
  double x0_mm = 0.0, z1_mm = 0.0;
  cv::Point2d to_mm(double col, double row) const { return {x0_mm + (col + 0.5) * mm_per_px, z1_mm - (row + 0.5) * mm_per_px}; }
};

struct PhotoMeasurement {
  DrawdownAngles angles;
  DrawdownProfiles profiles;  ///< metres
  RectifiedView view;
};

/// Rectifies the photo (apparatus region plus a margin) and marks the analysis region of both boxes.
RectifiedView rectify_photo(const cv::Mat& photo, const Calibration& calibration, const ApparatusGeometry& geometry,
                            const PhotoOptions& options);

/// Full photo pipeline. Throws NoMaterialError if no material is found, InputError if the photo size disagrees
/// with the calibration's image_size.
PhotoMeasurement measure_photo(const cv::Mat& photo, const Calibration& calibration,
                               const ApparatusGeometry& geometry, const PhotoOptions& options,
                               const std::string& source);

}  // namespace dd::postproc
