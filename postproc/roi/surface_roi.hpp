#pragma once
/// Generic surface-angle mode for other rigs: the angle of the material's free surface inside a region of
/// interest (polygon or circle, photo pixels), and the GranuDrum special case (drum found automatically).
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "postproc/image/segmentation.hpp"

namespace dd::postproc {

/// Region of interest in photo pixels: a polygon (>= 3 vertices) or a circle (radius > 0).
struct Roi {
  std::vector<cv::Point2d> polygon;
  cv::Point2d centre{0, 0};
  double radius = 0.0;
  bool is_circle() const { return radius > 0.0; }
  /// Parses "circle:CX,CY,R" or "poly:X1,Y1,X2,Y2,X3,Y3[,...]"; throws InputError naming `source`.
  static Roi parse(const std::string& spec, const std::string& source = "--roi");
};

struct SurfaceOptions {
  SegmentOptions segment;           ///< default: dark material (drum images)
  double window_fraction = 0.15;    ///< circle: fit columns within +- this fraction of the radius of the centre
  double edge_fraction = 0.96;      ///< circle: ignore pixels beyond this fraction of the radius (drum wall)
  int run_px = 4;                   ///< a surface pixel needs this many material pixels below it
  bool remove_annotations = true;   ///< replace strongly coloured drawn marks before segmenting
  SurfaceOptions() { segment.feature = SegmentFeature::dark; segment.open_px = 3; segment.close_px = 5; segment.smooth_px = 3; segment.min_area_px = 200; }
};

struct SurfaceAngle {
  double angle_deg = 0.0;        ///< free surface from horizontal (image rows), [0, 90]
  double uncertainty_deg = 0.0;  ///< one sigma from the fit residuals
  double r2 = 0.0;
  std::size_t n_points = 0;
  std::vector<cv::Point2d> surface_px;  ///< surface points offered to the fit
  cv::Point2d segment_a, segment_b;     ///< fitted line over the fitted columns, pixels
  Roi roi;                              ///< the region used (the found drum in drum mode)
};

/// Angle of the free surface inside `roi`: segmentation within the ROI, the top material pixel per column
/// (with a material run below), robust line fit. NoMaterialError if nothing is found.
SurfaceAngle measure_surface_in_roi(const cv::Mat& bgr, const Roi& roi, const SurfaceOptions& options,
                                    const std::string& source);

/// Finds the drum (RANSAC circle on the outline of the largest dark region: the drum wall it lies against)
/// wherever it is in the frame. InputError if no circle is found.
Roi find_drum(const cv::Mat& bgr, const std::string& source);

/// GranuDrum dynamic angle of repose: find_drum, then measure_surface_in_roi with the central window.
SurfaceAngle measure_drum(const cv::Mat& bgr, const SurfaceOptions& options, const std::string& source);

/// Draws the ROI, surface points, fitted line and angle label on a copy of the image.
cv::Mat annotate_surface(const cv::Mat& bgr, const SurfaceAngle& angle, const std::string& title);

}  // namespace dd::postproc
