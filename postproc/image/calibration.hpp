#pragma once
/// Camera calibration of a photo: reference points with pixel positions and apparatus coordinates (x, z) in mm on
/// the front plane; a homography maps pixels to apparatus coordinates. File format: docs/angles.md.
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "solver/geometry/apparatus_geometry.hpp"

namespace dd::postproc {

struct CalibrationPoint {
  cv::Point2d pixel;         ///< column, row (image pixels, origin top-left)
  cv::Point2d apparatus_mm;  ///< x, z in mm
};

struct Calibration {
  std::vector<CalibrationPoint> points;
  cv::Matx33d app_from_px = cv::Matx33d::eye();  ///< homogeneous: [x_mm, z_mm, 1] ~ H [col, row, 1]
  cv::Size image_size{0, 0};                     ///< optional expected photo size (0 = not checked)
  std::optional<ApparatusGeometry> geometry;     ///< optional [apparatus] table
  double rms_error_px = 0.0;                     ///< reprojection rms of the reference points
  std::string source;

  cv::Point2d to_apparatus_mm(const cv::Point2d& px) const;
  cv::Point2d to_pixel(const cv::Point2d& mm) const;
};

/// Validates the points (at least 4, no duplicates, four of them in general position) and computes the
/// homography (cv::findHomography, least squares). Throws InputError naming `source` and the problem.
Calibration make_calibration(std::vector<CalibrationPoint> points, const std::string& source);

/// Reads a calibration TOML file. IoError if unreadable, InputError if malformed or degenerate.
Calibration load_calibration(const std::string& path);

/// Writes a calibration TOML file (atomically).
void save_calibration(const std::string& path, const Calibration& calibration);
/// The TOML text save_calibration writes.
std::string calibration_text(const Calibration& calibration);

}  // namespace dd::postproc
