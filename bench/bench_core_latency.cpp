/// What it costs to move data between two cores on this machine, part of the cost of the solver's second thread:
/// - the one-way latency of a cache line passed between two threads pinned to two CPUs (a flag ping-pong);
/// - an OpenMP barrier of 2 threads inside one parallel region;
/// - entering and leaving an empty parallel region of 2 threads (the fork and join of every time step).
/// Prints medians and ranges over several repetitions. Not a test: the figures depend on the machine.
#include <omp.h>
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "bench_common.hpp"

namespace {

using Clock = std::chrono::steady_clock;

bool pin_to(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  return pthread_setaffinity_np(pthread_self(), sizeof set, &set) == 0;
}

/// Round trips of one flag between CPUs a and b; returns the one-way time, ns.
double one_way_ns(int cpu_a, int cpu_b, long trips) {
  alignas(128) static std::atomic<long> flag;
  flag.store(0);
  // The caller's affinity is restored at the end: OpenMP threads started later inherit it, and two spinning threads
  // on one CPU would make the barrier figures meaningless.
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

double barrier_ns(long count) {
  double s = 0;
#pragma omp parallel num_threads(2)
  {
#pragma omp barrier
    const auto t0 = Clock::now();
    for (long i = 0; i < count; ++i) {
#pragma omp barrier
    }
#pragma omp master
    s = std::chrono::duration<double>(Clock::now() - t0).count();
  }
  return s / static_cast<double>(count) * 1e9;
}

double region_ns(long count) {
  volatile int sink = 0;
  const auto t0 = Clock::now();
  for (long i = 0; i < count; ++i) {
#pragma omp parallel num_threads(2)
    {
      if (omp_get_thread_num() == 1) sink = sink + 1;
    }
  }
  return std::chrono::duration<double>(Clock::now() - t0).count() / static_cast<double>(count) * 1e9;
}

void report(const char* what, std::vector<double> v) {
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  std::printf("| %s | %.0f | %.0f-%.0f |\n", what, dd::bench::median(v), *lo, *hi);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Core-to-core latency, OpenMP barrier and parallel-region cost on 2 CPUs"};
  int reps = 7, cpu_a = 0, cpu_b = 1;
  long trips = 1'000'000, barriers = 200'000, regions = 100'000;
  app.add_option("--reps", reps, "repetitions of each measurement")->check(CLI::Range(1, 1000));
  app.add_option("--cpu-a", cpu_a, "first CPU of the ping-pong")->check(CLI::NonNegativeNumber);
  app.add_option("--cpu-b", cpu_b, "second CPU of the ping-pong")->check(CLI::NonNegativeNumber);
  app.add_option("--trips", trips, "round trips per repetition")->check(CLI::Range(1000L, 1'000'000'000L));
  CLI11_PARSE(app, argc, argv);
  cpu_set_t allowed;
  sched_getaffinity(0, sizeof allowed, &allowed);
  auto usable = [&](int cpu) { return cpu < CPU_SETSIZE && CPU_ISSET(cpu, &allowed); };
  if (cpu_a == cpu_b || !usable(cpu_a) || !usable(cpu_b)) {
    std::fprintf(stderr, "bench_core_latency: --cpu-a %d and --cpu-b %d must be two distinct CPUs this process may use "
                 "(%d of them)\n", cpu_a, cpu_b, CPU_COUNT(&allowed));
    return 1;
  }
  std::vector<double> lat, bar, reg;
  // The ping-pong first: with OMP_WAIT_POLICY=ACTIVE, OpenMP's idle threads spin after a region, and one sharing
  // cpu_b with the partner thread doubles the latency measured.
  for (int r = 0; r < reps; ++r) lat.push_back(one_way_ns(cpu_a, cpu_b, trips));
  for (int r = 0; r < reps; ++r) {
    bar.push_back(barrier_ns(barriers));
    reg.push_back(region_ns(regions));
  }
  std::printf("OMP_WAIT_POLICY=%s, %d repetitions, CPUs %d and %d\n\n", std::getenv("OMP_WAIT_POLICY") ?
              std::getenv("OMP_WAIT_POLICY") : "(default)", reps, cpu_a, cpu_b);
  std::printf("| what | median, ns | range, ns |\n|---|---|---|\n");
  report("cache line, one way between the two CPUs", lat);
  report("OpenMP barrier, 2 threads", bar);
  report("empty parallel region, 2 threads (fork and join)", reg);
  return 0;
}
