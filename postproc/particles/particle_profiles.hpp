#pragma once
/// Free-surface profiles of a draw-down test from particle positions (banding, peer practice of
/// docs/physics.md "Angle measurement from particle positions").
#include <string>

#include "postproc/drawdown/drawdown_profiles.hpp"
#include "postproc/particles/particles.hpp"
#include "solver/geometry/apparatus_geometry.hpp"

namespace dd::postproc {

/// Which depth (y) of the boxes the profiles read (docs/angles.md "Depth regions"):
/// - all: every slice from the front to the back wall;
/// - front: only particles within `front_depth_diameters` of the front (Perspex) wall, as the camera sees the
///   crater and heap through it;
/// - bulk: only particles farther than `wall_gap_diameters` from the front, back and side walls, leaving out the
///   layer that wall adhesion can hold on them; in the upper box only those of them connected to its floor
///   through touching particles (the bed, without clusters that hang from a wall or still fall);
/// - front_bed: the bed that the camera sees through the gaps of a layer adhesion holds on the Perspex: centres
///   between `front_skip_diameters` and `front_skip_diameters + front_bed_depth_diameters` from the front wall,
///   kept away from the side walls and connected to the floor as in the bulk.
enum class DepthRegion { all, front, bulk, front_bed };

struct BandOptions {
  double band_width_diameters = 1.0;      ///< band width across x (or z for crater walls), particle diameters
  double isolation_diameters = 1.5;       ///< a particle without a neighbour centre within this is skipped
  double slice_thickness_diameters = 4.0; ///< depth (y) slice thickness; per-slice tops are averaged over slices
  DepthRegion depth_region = DepthRegion::all;
  double front_depth_diameters = 1.0;     ///< front: centres within this of the front wall, particle diameters
  double wall_gap_diameters = 2.0;        ///< bulk: centres farther than this from every wall, particle diameters
  double front_skip_diameters = 1.0;      ///< front_bed: depth at the front wall left out (the adhered layer), diameters
  double front_bed_depth_diameters = 3.0; ///< front_bed: depth read behind the skipped layer, particle diameters
  void validate() const;                  ///< throws InputError naming the bad value
};

/// "all", "front", "bulk", "front_bed"; parse_depth_region throws InputError naming `what` and the allowed values.
const char* to_string(DepthRegion r);
DepthRegion parse_depth_region(const std::string& text, const std::string& what);

/// Builds the profiles: per depth slice and band the extreme non-isolated particle surface (top z + r for heights,
/// innermost edge for crater walls), then the mean over the slices. Diameter = 2 x median radius.
/// Throws InputError if the snapshot is empty.
DrawdownProfiles profiles_from_particles(const Particles& particles, const ApparatusGeometry& geometry,
                                         const BandOptions& options);

/// Particles whose centre lies in neither box (dd::apparatus_region, solver/geometry/frame.hpp): beside the boxes,
/// below the lower floor, or outside the depth. The profiles do not read them.
std::size_t count_outside_apparatus(const Particles& particles, const ApparatusGeometry& geometry);

/// Moves particles from a foreign frame into ours: x -= offset_m, where offset_m is the position of our origin in
/// their frame (dem-angles --frame-offset).
void apply_frame_offset(Particles& particles, const Eigen::Vector3d& offset_m);

}  // namespace dd::postproc
