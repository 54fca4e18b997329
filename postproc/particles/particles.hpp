#pragma once
/// A particle snapshot as postproc needs it: positions and radii in apparatus coordinates, metres.
#include <string>
#include <vector>

#include <Eigen/Core>

namespace dd::postproc {

struct Particles {
  std::vector<Eigen::Vector3d> position_m;  ///< centres (x, y, z), m
  std::vector<double> radius_m;             ///< radii, m
  std::string source;                       ///< file (and snapshot or time step) they came from
  std::size_t size() const { return position_m.size(); }
};

}  // namespace dd::postproc
