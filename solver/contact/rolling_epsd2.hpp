#pragma once
/// EPSD2 rolling resistance (LIGGGHTS rolling_friction epsd2): the EPSD spring with k_r = k_t R*^2, no damping.
#include "solver/contact/rolling_epsd.hpp"

namespace dd::contact {

/// k_r = k_t R*^2, N m/rad, with k_t the Mindlin tangential stiffness.
DD_INLINE double epsd2_rolling_stiffness(double k_t, double r_eff) { return k_t * r_eff * r_eff; }

}  // namespace dd::contact
