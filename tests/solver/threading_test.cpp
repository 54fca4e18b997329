// Thread-count handling of dd::Simulation: a one-thread simulation skips the OpenMP region (simulation.cpp), which
// must stay correct when the caller runs several simulations from its own OpenMP threads; and the row partition
// shared by every phase gives the same trajectories as before at any thread count.
#include <catch2/catch.hpp>

#include <omp.h>

#include <algorithm>
#include <vector>

#include "solver/run/settled_bed.hpp"

using namespace dd;

namespace {

Simulation small_bed(int threads) {
  bed::BedSpec b;
  b.count = 300;
  b.threads = threads;
  return bed::make_bed(b);
}

// Long enough for the lattice to land on the floor: contacts, overlaps and several list rebuilds.
constexpr int kFallSteps = 3000;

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

TEST_CASE("run_steps holds one region over many steps: the same bits as step() one at a time", "[threads]") {
  for (int threads : {1, 2, 3, 4}) {
    Simulation held = small_bed(threads), single = small_bed(threads);
    const std::int64_t rebuilds_before = held.rebuild_count();
    CHECK(held.run_steps(kFallSteps) == kFallSteps);
    for (int k = 0; k < kFallSteps; ++k) single.step();
    INFO("threads " << threads);
    CHECK(held.rebuild_count() - rebuilds_before > 2);  // the region was left and entered again in between
    CHECK(held.max_overlap_fraction() > 0);
    CHECK(held.rebuild_count() == single.rebuild_count());
    CHECK(held.step_count() == single.step_count());
    CHECK(held.time_s() == single.time_s());
    CHECK(held.particles().x == single.particles().x);
    CHECK(held.particles().v == single.particles().v);
    CHECK(held.particles().w == single.particles().w);
    CHECK(held.wall_forces() == single.wall_forces());
    CHECK(held.max_overlap_fraction() == single.max_overlap_fraction());
  }
}

TEST_CASE("run_steps stops within one step of the first overlap above its limit and names that step", "[threads]") {
  for (int threads : {1, 2, 3}) {
    INFO("threads " << threads);
    // The step-by-step reference at this thread count: each step's largest overlap. The limit is half the largest,
    // so that it is first exceeded inside the run, not at its first step.
    Simulation ref = small_bed(threads);
    const std::int64_t step0 = ref.step_count();
    std::vector<double> overlap, time;
    for (int k = 0; k < kFallSteps; ++k) {
      ref.step();
      overlap.push_back(ref.max_overlap_fraction());
      time.push_back(ref.time_s());
    }
    const double limit = 0.5 * *std::max_element(overlap.begin(), overlap.end());
    const auto first = std::find_if(overlap.begin(), overlap.end(), [&](double o) { return o > limit; }) -
                       overlap.begin();
    REQUIRE(first > 10);
    Simulation s = small_bed(threads);
    const std::int64_t done = s.run_steps(kFallSteps, limit);
    CHECK(s.overlap_step() == step0 + first + 1);
    CHECK(done >= first + 1);
    CHECK(done <= first + 2);
    CHECK(s.overlap_fraction() == overlap[static_cast<std::size_t>(first)]);
    CHECK(s.overlap_time_s() == time[static_cast<std::size_t>(first)]);
    Simulation below = small_bed(threads);
    CHECK(below.run_steps(first, limit) == first);
    CHECK(below.overlap_step() == -1);  // not yet above the limit
  }
}
