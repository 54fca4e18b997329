#pragma once
/// Synthetic particle snapshots with known crater and heap slopes (tests, demos): a jittered cubic packing below
/// the surface of a SyntheticScene.
#include "postproc/image/synthetic_photo.hpp"
#include "postproc/particles/particles.hpp"

namespace dd::postproc {

/// Fills the upper box below scene.upper_surface_mm and the lower box below scene.heap_surface_mm with spheres of
/// radius `radius_m` (+-10 %), centres on a cubic lattice of one diameter jittered by +-50 % of it (no lattice staircase), no centre above
/// the surface minus one radius. `arching` instead keeps the upper box full to the fill height and puts a
/// one-particle layer under the slot.
Particles synthetic_heap(const SyntheticScene& scene, double radius_m, unsigned seed, bool arching = false);

}  // namespace dd::postproc
