#include "postproc/particles/synthetic_heap.hpp"

#include <cmath>

#include <opencv2/core.hpp>

namespace dd::postproc {

Particles synthetic_heap(const SyntheticScene& sc, double radius_m, unsigned seed, bool arching) {
  const ApparatusGeometry& g = sc.geometry;
  cv::RNG rng(seed);
  Particles p;
  p.source = "synthetic heap";
  const double d = 2.0 * radius_m, jit = 0.5 * d;
  auto fill = [&](double half_w, double half_d, double z_lo, double z_hi, auto top_of) {
    for (double x = -half_w + radius_m; x <= half_w - radius_m; x += d)
      for (double y = -half_d + radius_m; y <= half_d - radius_m; y += d)
        for (double z = z_lo + radius_m; z <= z_hi; z += d) {
          const double r = radius_m * rng.uniform(0.9, 1.1);
          Eigen::Vector3d c(x + rng.uniform(-jit, jit), y + rng.uniform(-jit, jit), z + rng.uniform(-jit, jit));
          c.x() = std::clamp(c.x(), -half_w + r, half_w - r);
          if (c.z() + r > top_of(c.x())) continue;
          p.position_m.push_back(c);
          p.radius_m.push_back(r);
        }
  };
  const double fill_h = g.fill_height_m;
  if (arching) {
    fill(0.5 * g.upper_width_m, 0.5 * g.upper_depth_m, 0.0, fill_h, [&](double) { return fill_h; });
    const double floor = g.lower_floor_z_m();
    fill(0.05, 0.5 * g.lower_depth_m, floor, floor + d, [&](double) { return floor + 1.2 * d; });
    return p;
  }
  fill(0.5 * g.upper_width_m, 0.5 * g.upper_depth_m, 0.0, fill_h, [&](double x) {
    const double s = 1e-3 * sc.upper_surface_mm(1000 * x);
    return s > 0 ? s : -1.0;
  });
  fill(0.5 * g.lower_width_m, 0.5 * g.lower_depth_m, g.lower_floor_z_m(), 0.0,
       [&](double x) { return 1e-3 * sc.heap_surface_mm(1000 * x); });
  return p;
}

}  // namespace dd::postproc
