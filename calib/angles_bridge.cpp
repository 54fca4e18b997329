#include "angles_bridge.hpp"

#include <limits>

namespace dd::calib {

AngleResult measure_angles(const std::string& /*run_h5*/) {
  // TODO(merge): call dd_postproc's angle measurement here once postproc/ is merged (target dd_postproc);
  // until then every angle is NaN, so dem-iso reports the angle targets as "no data" and does not use them.
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  return {nan, nan, nan, nan};
}

}  // namespace dd::calib
