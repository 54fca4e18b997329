#pragma once
/// What bench_core_latency and bench_cpu_speed share: pinning the calling thread, and the one-way latency of a
/// cache line passed between two CPUs.
#include <pthread.h>
#include <sched.h>

#include <atomic>
#include <chrono>
#include <thread>

namespace dd::bench {

/// Pins the calling thread to `cpu`; false when this process may not run there.
inline bool pin_to(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  return pthread_setaffinity_np(pthread_self(), sizeof set, &set) == 0;
}

/// `trips` round trips of one flag between a thread on CPU a (the caller) and one on CPU b; the one-way time, ns.
/// On the development VM this tells where the host put the two vCPUs: about 50-105 ns at some times and 230-280 ns
/// at others, and small.toml's 2-thread efficiency follows it (bench/results/liggghts-side-by-side-history.md, round
/// of 2026-12-14 16:30).
inline double one_way_ns(int cpu_a, int cpu_b, long trips) {
  using Clock = std::chrono::steady_clock;
  alignas(128) static std::atomic<long> flag;
  flag.store(0);
  // The caller's affinity is restored at the end: OpenMP threads started later inherit it, and two spinning threads
  // on one CPU would make later figures meaningless.
  cpu_set_t saved;
  pthread_getaffinity_np(pthread_self(), sizeof saved, &saved);
  std::thread partner([&] {
    pin_to(cpu_b);
    for (long i = 0; i < trips; ++i) {
      while (flag.load(std::memory_order_acquire) != 2 * i + 1) {
      }
      flag.store(2 * i + 2, std::memory_order_release);
    }
  });
  pin_to(cpu_a);
  const auto t0 = Clock::now();
  for (long i = 0; i < trips; ++i) {
    flag.store(2 * i + 1, std::memory_order_release);
    while (flag.load(std::memory_order_acquire) != 2 * i + 2) {
    }
  }
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  partner.join();
  pthread_setaffinity_np(pthread_self(), sizeof saved, &saved);
  return s / static_cast<double>(trips) / 2.0 * 1e9;
}

}  // namespace dd::bench
