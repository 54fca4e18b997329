#pragma once
/// The draw-down apparatus as walls (docs/coordinates-and-run-file.md).
#include <vector>

#include "solver/geometry/apparatus_geometry.hpp"
#include "solver/geometry/wall.hpp"

namespace dd {

/// Wall material slots used by build_apparatus.
enum ApparatusMaterial : int { kMaterialUpperBox = 0, kMaterialFlaps = 1, kMaterialLowerBox = 2 };

struct ApparatusWalls {
  std::vector<RectWall> walls;
  int flap_index = -1;  ///< the wall removed when the flaps open
  DomainBox domain;
};

/// Upper box (4 side walls of height `wall_height_m`, two floor plates beside the slot, one flap plate
/// closing the slot) and the open lower box. `margin_m` pads the domain box.
ApparatusWalls build_apparatus(const ApparatusGeometry& g, double wall_height_m, double margin_m);

}  // namespace dd
