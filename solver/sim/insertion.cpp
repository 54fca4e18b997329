#include "solver/sim/insertion.hpp"

#include <algorithm>
#include <cmath>

#include "solver/core/errors.hpp"

namespace dd {

double min_radius(const ParticleSpec& s) {
  if (s.radius_distribution == "uniform") return s.radius_min_m;
  return *std::min_element(s.radii_m.begin(), s.radii_m.end());
}

double max_radius(const ParticleSpec& s) {
  if (s.radius_distribution == "uniform") return s.radius_max_m;
  return *std::max_element(s.radii_m.begin(), s.radii_m.end());
}

double mean_particle_volume(const ParticleSpec& s) {
  if (s.radius_distribution == "uniform") {
    const double a = s.radius_min_m, b = s.radius_max_m;
    // E[r^3] for r uniform on [a, b].
    const double mean_r3 = b > a ? (std::pow(b, 4) - std::pow(a, 4)) / (4.0 * (b - a)) : a * a * a;
    return 4.0 / 3.0 * M_PI * mean_r3;
  }
  double v = 0;
  for (std::size_t k = 0; k < s.radii_m.size(); ++k) v += s.number_fractions[k] * std::pow(s.radii_m[k], 3);
  return 4.0 / 3.0 * M_PI * v;
}

std::int64_t particle_count_for_fill(const CaseConfig& c) {
  if (c.fill.particle_count > 0) return c.fill.particle_count;
  const auto& a = c.apparatus;
  const double volume = a.upper_width_m * a.upper_depth_m * a.fill_height_m;
  return std::max<std::int64_t>(1, std::llround(c.fill.packing_fraction * volume / mean_particle_volume(c.particles)));
}

namespace {

double draw_radius(const ParticleSpec& s, SeededStream& rng) {
  if (s.radius_distribution == "uniform") return rng.uniform(s.radius_min_m, s.radius_max_m);
  double u = rng.uniform(), acc = 0;
  for (std::size_t k = 0; k < s.radii_m.size(); ++k) {
    acc += s.number_fractions[k];
    if (u < acc) return s.radii_m[k];
  }
  return s.radii_m.back();
}

}  // namespace

InsertionResult insert_upper_box(const CaseConfig& c, std::int64_t count) {
  const auto& a = c.apparatus;
  const double r_max = max_radius(c.particles);
  const double spacing = 2.1 * r_max;
  const double clearance = 1.02 * r_max;  // keep the first insertion off the walls
  const int nx = static_cast<int>(std::floor((a.upper_width_m - 2 * clearance) / spacing)) + 1;
  const int ny = static_cast<int>(std::floor((a.upper_depth_m - 2 * clearance) / spacing)) + 1;
  if (nx < 1 || ny < 1 || a.upper_depth_m < 2 * clearance)
    throw ConfigError("the upper box (" + std::to_string(a.upper_width_m) + " x " + std::to_string(a.upper_depth_m) +
                      " m) is too small for particles of radius " + std::to_string(r_max) + " m");
  const double x0 = -0.5 * (nx - 1) * spacing, y0 = -0.5 * (ny - 1) * spacing;
  SeededStream rng(c.seed);
  InsertionResult out;
  const double jitter = 0.5 * (spacing - 2 * r_max);
  for (std::int64_t k = 0; k < count; ++k) {
    const std::int64_t layer = k / (static_cast<std::int64_t>(nx) * ny);
    const std::int64_t in_layer = k % (static_cast<std::int64_t>(nx) * ny);
    const int ix = static_cast<int>(in_layer % nx), iy = static_cast<int>(in_layer / nx);
    const double r = draw_radius(c.particles, rng);
    const double slack = jitter + (r_max - r);  // smaller spheres may wander further
    Vec3 pos(x0 + ix * spacing, y0 + iy * spacing, clearance + static_cast<double>(layer) * spacing);
    pos.x() += rng.uniform(-slack, slack);
    pos.y() += rng.uniform(-slack, slack);
    pos.z() += rng.uniform(0.0, slack);
    pos.x() = std::clamp(pos.x(), -0.5 * a.upper_width_m + 1.01 * r, 0.5 * a.upper_width_m - 1.01 * r);
    pos.y() = std::clamp(pos.y(), -0.5 * a.upper_depth_m + 1.01 * r, 0.5 * a.upper_depth_m - 1.01 * r);
    out.particles.add(k, pos, r, c.particles.density_kg_m3);
    out.top_z_m = std::max(out.top_z_m, pos.z() + r);
  }
  return out;
}

}  // namespace dd
