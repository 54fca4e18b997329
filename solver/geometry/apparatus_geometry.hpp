#pragma once
/// Dimensions of the draw-down apparatus (docs/coordinates-and-run-file.md), metres.
/// Defaults are the paper's known values plus the documented assumptions of docs/physics.md.

namespace dd {

struct ApparatusGeometry {
  double upper_width_m = 0.300;   ///< assumed (not in the paper)
  double upper_depth_m = 0.100;   ///< paper
  double upper_height_m = 0.350;  ///< walls above the fill height
  double fill_height_m = 0.300;   ///< paper
  double slot_width_m = 0.150;    ///< paper: 90, 120 or 150 mm
  double lower_width_m = 0.600;   ///< assumed
  double lower_depth_m = 0.180;   ///< paper
  double lower_drop_m = 0.400;    ///< assumed: lower floor below the upper floor

  double lower_floor_z_m() const { return -lower_drop_m; }
};

}  // namespace dd
