#pragma once
/// Free-surface profiles of a draw-down test from particle positions (banding, peer practice of
/// ../shared/physics.md "Angle measurement from particle positions").
#include "postproc/drawdown/drawdown_profiles.hpp"
#include "postproc/particles/particles.hpp"
#include "solver/geometry/apparatus_geometry.hpp"

namespace dd::postproc {

struct BandOptions {
  double band_width_diameters = 1.0;      ///< band width across x (or z for crater walls), particle diameters
  double isolation_diameters = 1.5;       ///< a particle without a neighbour centre within this is skipped
  double slice_thickness_diameters = 4.0; ///< depth (y) slice thickness; per-slice tops are averaged over slices
  void validate() const;                  ///< throws InputError naming the bad value
};

/// Builds the profiles: per depth slice and band the extreme non-isolated particle surface (top z + r for heights,
/// innermost edge for crater walls), then the mean over the slices. Diameter = 2 x median radius.
/// Throws InputError if the snapshot is empty.
DrawdownProfiles profiles_from_particles(const Particles& particles, const ApparatusGeometry& geometry,
                                         const BandOptions& options);

}  // namespace dd::postproc
