#pragma once
/// Iso-lines by marching squares on a raster (nodes = cell centres); ambiguous saddles are split by the
/// mean of the four corners.
#include <vector>

#include "calib/surface/raster.hpp"

namespace dd::calib {

struct Segment {
  double x0, y0, x1, y1;  ///< field coordinates (mu_pp, mu_r)
};

std::vector<Segment> iso_segments(const Raster& r, double level);
/// Outline of a mask (the 0.5 iso-line of the 0/1 raster).
std::vector<Segment> mask_outline(const Mask& m, const Raster& like);

}  // namespace dd::calib
