#pragma once
/// A barrier for the threads of one OpenMP team that waits in user space.
///
/// Why: libgomp's barrier ends in a futex wake system call even when no thread sleeps, and on the development VM
/// (KVM, page-table isolation on) that made one barrier of 2 threads cost about 1.6 us, six times the 0.25 us one
/// cache line takes from one core to the other (bench_core_latency). The time step has two barriers, and a step
/// of small.toml's speed case is about 30 us on each of 2 threads.
///
/// How: each thread owns a padded counter of the barriers it has reached. A thread arriving at its k-th barrier
/// stores k in its counter (release) and waits until every other counter is at least k (acquire). So the writes of
/// every thread before the barrier are seen by every thread after it, and with 2 threads the wait is one line
/// passed each way. A thread may run ahead into the next barrier: it only raises its own counter, which the others
/// compare with >=.
///
/// Waiting spins with pause for about 50 us, then yields the CPU at each check for about 1 ms, then sleeps 50 us
/// between checks, so threads that share a CPU (more threads than CPUs, or test suites run side by side) still make
/// progress. With OMP_WAIT_POLICY=PASSIVE the OpenMP barrier is used instead, so that a user who asked for passive
/// waiting gets it.
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace dd {

class TeamBarrier {
 public:
  /// `spin`: wait in user space; false: the OpenMP barrier. By default spin unless OMP_WAIT_POLICY is PASSIVE.
  explicit TeamBarrier(bool spin = !passive_wait_policy()) : spin_(spin) {}

  /// Before a parallel region of `threads` threads, by one thread outside it: counters to zero. Each region starts
  /// from zero, so a region that ended early (an exception) leaves nothing behind.
  void reset(int threads) {
    if (static_cast<int>(slots_.size()) != threads) slots_ = std::vector<Slot>(static_cast<std::size_t>(threads));
    for (auto& s : slots_) s.count.store(0, std::memory_order_relaxed);
  }

  /// By every thread of the team, `tid` its omp_get_thread_num(). A team smaller than reset()'s count (a region
  /// nested in another, nesting off) waits for its own threads only, as an OpenMP barrier would.
  void wait(int tid) {
    const int n = std::min(static_cast<int>(slots_.size()), omp_get_num_threads());
    if (n <= 1) return;
    if (!spin_) {
#pragma omp barrier
      return;
    }
    auto& own = slots_[static_cast<std::size_t>(tid)].count;
    const std::uint64_t k = own.load(std::memory_order_relaxed) + 1;
    own.store(k, std::memory_order_release);
    for (int u = 0; u < n; ++u) {
      if (u == tid) continue;
      const auto& other = slots_[static_cast<std::size_t>(u)].count;
      if (other.load(std::memory_order_acquire) >= k) continue;
      wait_for(other, k);
    }
  }

 private:
  struct alignas(64) Slot {
    std::atomic<std::uint64_t> count{0};
    Slot() = default;
    Slot(const Slot& o) : count(o.count.load(std::memory_order_relaxed)) {}
    Slot& operator=(const Slot& o) {
      count.store(o.count.load(std::memory_order_relaxed), std::memory_order_relaxed);
      return *this;
    }
  };

  static void wait_for(const std::atomic<std::uint64_t>& c, std::uint64_t k) {
    using Clock = std::chrono::steady_clock;
    constexpr auto kSpin = std::chrono::microseconds(50);
    // The clock is read only every 256 checks: it costs more than a check.
    Clock::time_point start{};
    for (std::uint32_t spins = 1;; ++spins) {
      if (c.load(std::memory_order_acquire) >= k) return;
      if (spins < 256 || (spins & 255) != 0) {
        pause();
        continue;
      }
      if (spins == 256) start = Clock::now();
      else if (Clock::now() - start > kSpin) break;
    }
    // Yield for about a millisecond, then sleep between checks: a team that shares its CPUs with other busy
    // processes (a sweep with more runs x threads than cores) then leaves them the CPU instead of yielding in turn.
    constexpr auto kYield = std::chrono::milliseconds(1);
    for (std::uint32_t yields = 1; c.load(std::memory_order_acquire) < k; ++yields) {
      if ((yields & 63) == 0 && Clock::now() - start > kYield) {
        while (c.load(std::memory_order_acquire) < k) std::this_thread::sleep_for(std::chrono::microseconds(50));
        return;
      }
      std::this_thread::yield();
    }
  }

  static void pause() {
#if defined(__x86_64__) || defined(__i386__)
    _mm_pause();
#endif
  }

  /// OMP_WAIT_POLICY=PASSIVE (any case), read once.
  static bool passive_wait_policy() {
    static const bool p = [] {
      const char* v = std::getenv("OMP_WAIT_POLICY");
      std::string s = v ? v : "";
      std::transform(s.begin(), s.end(), s.begin(), [](unsigned char ch) { return std::toupper(ch); });
      return s == "PASSIVE";
    }();
    return p;
  }

  bool spin_;
  std::vector<Slot> slots_;
};

}  // namespace dd
