// dd::TeamBarrier (sim/team_barrier.hpp): what a thread wrote before a barrier is seen by every thread after it,
// a thread running ahead into the next barrier does not let a slower one through early, and threads that share
// CPUs (more threads than this machine has) still finish.
#include <catch2/catch.hpp>

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

#include "solver/sim/team_barrier.hpp"

using namespace dd;

namespace {

/// Rounds of: every thread writes its slot (round and thread), barrier, every thread checks every slot, barrier.
/// The slots are relaxed atomics, so only the barrier can order a write before another thread's read: without it
/// the checks read the previous round's values. Returns the stale reads seen.
std::int64_t stale_reads(TeamBarrier& barrier, int threads, int rounds) {
  std::vector<std::atomic<std::int64_t>> slot(static_cast<std::size_t>(threads));
  for (auto& s : slot) s.store(-1);
  std::atomic<std::int64_t> stale{0};
  barrier.reset(threads);
#pragma omp parallel num_threads(threads)
  {
    const int tid = omp_get_thread_num();
    // The first thread does extra work each round, so that the others wait on it; the last one runs ahead.
    for (int r = 0; r < rounds; ++r) {
      if (tid == 0 && r % 7 == 0) {
        volatile double x = 1.0;
        for (int k = 0; k < 2000; ++k) x = x * 1.0000001;
      }
      slot[static_cast<std::size_t>(tid)].store(static_cast<std::int64_t>(r) * threads + tid,
                                                std::memory_order_relaxed);
      barrier.wait(tid);
      std::int64_t bad = 0;
      for (int u = 0; u < threads; ++u) {
        const std::int64_t expected = static_cast<std::int64_t>(r) * threads + u;
        bad += slot[static_cast<std::size_t>(u)].load(std::memory_order_relaxed) != expected;
      }
      stale += bad;
      barrier.wait(tid);
    }
  }
  return stale.load();
}

}  // namespace

TEST_CASE("TeamBarrier: every write before the barrier is seen after it", "[threads][barrier]") {
  for (const bool spin : {true, false}) {
    TeamBarrier barrier(spin);
    CAPTURE(spin);
    CHECK(stale_reads(barrier, 2, 20000) == 0);
    // Several regions with the same barrier: each starts from reset().
    CHECK(stale_reads(barrier, 2, 100) == 0);
  }
}

TEST_CASE("TeamBarrier: more threads than CPUs still finish (the spin gives way)", "[threads][barrier]") {
  // Twice the CPUs plus one: some threads of the team are always off a CPU, and a pure spin would wait for a time
  // slice at each barrier. The test's time limit (CTest) catches a hang.
  const int threads = 2 * static_cast<int>(std::max(1u, std::thread::hardware_concurrency())) + 1;
  TeamBarrier barrier(true);
  CHECK(stale_reads(barrier, threads, 300) == 0);
}
