#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products

namespace dd {
using Vec3 = Eigen::Vector3d;
}  // namespace dd
