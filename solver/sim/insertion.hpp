#pragma once
/// Seeded filling of the upper box without overlap.
#include <cstdint>

#include "solver/case/case_config.hpp"
#include "solver/sim/particles.hpp"

namespace dd {

/// Deterministic random stream (splitmix64): the same seed gives the same numbers on every platform.
class SeededStream {
 public:
  explicit SeededStream(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }

 private:
  std::uint64_t state_;
};

/// Mean particle volume of the size distribution, m^3.
double mean_particle_volume(const ParticleSpec& spec);
/// Smallest and largest radius of the distribution, m.
double min_radius(const ParticleSpec& spec);
double max_radius(const ParticleSpec& spec);

/// Number of particles that fill the upper box to fill_height_m at the assumed packing fraction.
std::int64_t particle_count_for_fill(const CaseConfig& c);

struct InsertionResult {
  Particles particles;
  double top_z_m = 0.0;  ///< highest particle top of the loose lattice, m
};

/// Places particles on a jittered cubic lattice (spacing 2.1 R_max) inside the upper box from its floor up,
/// radii drawn from the distribution; no two particles overlap and none touches a wall.
InsertionResult insert_upper_box(const CaseConfig& c, std::int64_t count);

}  // namespace dd
