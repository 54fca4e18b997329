// Thread-count handling of dd::Simulation: a one-thread simulation skips the OpenMP region (simulation.cpp), which
// must stay correct when the caller runs several simulations from its own OpenMP threads; and the row partition
// shared by every phase gives the same trajectories as before at any thread count.
#include <catch2/catch.hpp>

#include <omp.h>

#include <vector>

#include "run/settled_bed.hpp"

using namespace dd;

namespace {

Simulation small_bed(int threads) {
  bed::BedSpec b;
  b.count = 300;
  b.threads = threads;
  return bed::make_bed(b);
}

}  // namespace

TEST_CASE("one-thread simulations stepped from a caller's OpenMP team equal the serial run", "[threads]") {
  // Different step counts per caller thread: had the simulations' barriers bound to the caller's team, the two
  // would wait on each other's barriers and hang or mix their steps.
  const std::int64_t steps[2] = {400, 250};  // the lattice falls and touches: contacts, walls and rebuilds
  std::vector<Simulation> ref;
  for (std::int64_t n : steps) {
    ref.push_back(small_bed(1));
    ref.back().run_steps(n);
  }
  REQUIRE(ref[0].pair_count() > 0);
  std::vector<std::vector<Vec3>> x(2), w(2);
#pragma omp parallel num_threads(2)
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    Simulation s = small_bed(1);
    s.run_steps(steps[t]);
    x[t] = s.particles().x;
    w[t] = s.particles().w;
  }
  for (std::size_t t = 0; t < 2; ++t) {
    INFO("caller thread " << t);
    CHECK(x[t] == ref[t].particles().x);
    CHECK(w[t] == ref[t].particles().w);
  }
}

TEST_CASE("trajectories at 2 and 3 threads are reproducible run to run", "[threads]") {
  for (int threads : {2, 3}) {
    Simulation a = small_bed(threads), b = small_bed(threads);
    a.run_steps(400);
    b.run_steps(400);
    INFO("threads " << threads);
    CHECK(a.particles().x == b.particles().x);
    CHECK(a.particles().w == b.particles().w);
  }
}
