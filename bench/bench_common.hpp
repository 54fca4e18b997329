#pragma once
/// What bench_solver and bench_isa share: the median, and the settled cohesive bed both time.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "solver/run/settled_bed.hpp"

namespace dd::bench {

inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// `count` spheres of 2.4-3 mm on a jittered FCC lattice (about 30 layers) with the paper's models, settled under
/// gravity for `settle_s` (the lattice falls and closes its gaps), then a third of that with velocities zeroed every
/// 5 ms. Settled on one thread: 2 threads suffer most when other jobs share the cores.
inline Simulation settled_bench_bed(long count, double settle_s) {
  bed::BedSpec b;
  b.count = count;
  b.r_min = 0.0024;
  b.r_max = 0.003;
  b.spacing_factor = 2.02;
  b.fcc = true;
  b.nx = b.ny = std::max(6, static_cast<int>(std::ceil(std::sqrt(count / 30.0))) + 1);
  b.threads = 1;
  Simulation sim = bed::make_bed(b);
  sim.run_steps(static_cast<std::int64_t>(settle_s / sim.dt_s()));
  bed::settle_bed(sim, settle_s / 3, 0.0, 500);
  return sim;
}

}  // namespace dd::bench
