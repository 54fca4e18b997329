#pragma once
/// Free-surface profiles of a draw-down test in the front plane (x, z), metres; produced from particles or photos
/// and consumed by the same fit (drawdown_fit.hpp), so experiment and simulation are measured alike.
#include <vector>

#include <Eigen/Core>

namespace dd::postproc {

struct DrawdownProfiles {
  std::vector<Eigen::Vector2d> upper_tops;    ///< upper box: surface height z per x band (x, z)
  std::vector<Eigen::Vector2d> crater_left;   ///< upper box, x < 0: innermost material x per z band (x, z)
  std::vector<Eigen::Vector2d> crater_right;  ///< upper box, x > 0: innermost material x per z band (x, z)
  std::vector<Eigen::Vector2d> heap;          ///< lower box: heap surface height per x band (x, z)
  double resolution_m = 0.001;                ///< band width or pixel size; floor of the robust-fit tolerance
};

}  // namespace dd::postproc
