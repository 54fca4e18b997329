#pragma once
/// Simulation as a photo: a particle snapshot rendered as the front view through the front wall, with the camera
/// of a calibration file (the inverse homography), so the photo pipeline measures simulation and experiment alike.
#include <opencv2/core.hpp>

#include "postproc/image/calibration.hpp"
#include "postproc/particles/particles.hpp"
#include "solver/geometry/apparatus_geometry.hpp"

namespace dd::postproc {

struct RenderOptions {
  double mm_per_px = 0.45;  ///< resolution of the orthographic front view
  unsigned seed = 1;        ///< particle tones and grain
};

/// Renders front-most particles (painter's order along +y) as textured discs over the apparatus background.
/// With `camera` (and its image_size, or the size `photo_size`), the view is projected into that photo frame;
/// without, the orthographic view is returned. `used` receives the calibration valid for the returned image.
cv::Mat render_snapshot(const Particles& particles, const ApparatusGeometry& geometry, const Calibration* camera,
                        cv::Size photo_size, Calibration* used, const RenderOptions& options = {});

}  // namespace dd::postproc
