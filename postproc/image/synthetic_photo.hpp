#pragma once
/// Synthetic front-view photos of the draw-down apparatus with a known surface (tests, demos): wet-sand texture,
/// frames and floor plates, loose grains, reflections, uneven light, blur, noise, keystone perspective, JPEG.
#include <opencv2/core.hpp>

#include "postproc/image/calibration.hpp"
#include "solver/geometry/apparatus_geometry.hpp"

namespace dd::postproc {

/// The known truth: straight crater walls from the slot edges, a heap with a slightly rounded crest.
struct SyntheticScene {
  ApparatusGeometry geometry;
  double shear_left_deg = 78.57, shear_right_deg = 78.57;  ///< crater walls, from horizontal
  double aor_left_deg = 28.7, aor_right_deg = 28.7;        ///< heap flanks, from horizontal
  double heap_height_m = 0.12;                             ///< crest above the lower floor (0 = no heap)
  double upper_surface_mm(double x_mm) const;  ///< material top in the upper box (0 where empty)
  double heap_surface_mm(double x_mm) const;   ///< material top in the lower box (floor where empty)
};

struct SyntheticPhotoOptions {
  int width_px = 1000, height_px = 1250;
  double perspective = 0.05;     ///< keystone: the top edge is this fraction narrower than the bottom
  double noise_sigma = 6.0;      ///< grey levels
  double blur_sigma_px = 1.0;
  double illumination = 0.45;    ///< brightness falls by up to this fraction across the frame
  int reflections = 3;           ///< bright streaks on the front wall
  int loose_grains = 40;         ///< small clumps lying in the empty regions
  int jpeg_quality = 80;         ///< JPEG round trip quality; 0 = none
  unsigned seed = 1;
};

struct SyntheticPhoto {
  cv::Mat image;            ///< BGR
  Calibration calibration;  ///< the eight box-front corners, image size and geometry
};

SyntheticPhoto render_synthetic_photo(const SyntheticScene& scene, const SyntheticPhotoOptions& options);

/// Adds the camera effects (reflections, uneven light, blur, noise, JPEG) to a clean BGR image in place.
void apply_camera_effects(cv::Mat& bgr, const SyntheticPhotoOptions& options);

/// Draws the background, box frames and floor plates of a rectified front view (x0, z1 = top-left, s mm/px).
void draw_apparatus_background(cv::Mat& bgr, const ApparatusGeometry& g, double x0_mm, double z1_mm, double s_mm,
                               unsigned seed);

/// Wet-sand texture (BGR, 8 bit) of the given size: base colour times fine grain and clump noise.
cv::Mat sand_texture(cv::Size size, double grain_px, unsigned seed);

}  // namespace dd::postproc
