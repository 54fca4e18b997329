#pragma once
/// Annotated images: surface points, fitted lines and angle labels drawn over the photo (or rendered view).
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "postproc/drawdown/drawdown_fit.hpp"
#include "postproc/image/calibration.hpp"

namespace dd::postproc {

/// Draws each side's fitted points (small dots), its fitted line (extended by 15 % each way) and a label
/// "shear L 78.6 +- 0.3 deg" onto a copy of `photo`; apparatus coordinates go through the calibration.
cv::Mat annotate_drawdown(const cv::Mat& photo, const Calibration& calibration, const DrawdownAngles& angles,
                          const std::string& title);

/// Paper Figure 8 style: two annotated images side by side at the same height, with titles.
cv::Mat side_by_side(const cv::Mat& left, const std::string& left_title, const cv::Mat& right,
                     const std::string& right_title);

/// Draws text with a dark outline so it reads on any background.
void put_label(cv::Mat& img, const std::string& text, cv::Point at, double scale, const cv::Scalar& colour);

}  // namespace dd::postproc
