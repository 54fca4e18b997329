/// What it costs to move data between two cores on this machine, part of the cost of the solver's second thread:
/// - the one-way latency of a cache line passed between two threads pinned to two CPUs (a flag ping-pong);
/// - an OpenMP barrier of 2 threads inside one parallel region, and the solver's own (dd::TeamBarrier, spinning);
/// - entering and leaving an empty parallel region of 2 threads (the fork and join of every time step);
/// - lockstep: two threads doing equal, private work (nothing shared) with a barrier after every step, against one
///   thread doing the same steps alone: the 2-thread efficiency this machine allows a time-stepping code whose
///   work is perfectly balanced and shares no data, at a step length like small's and medium10k's. The barrier is
///   the solver's (dd::TeamBarrier: OpenMP's with OMP_WAIT_POLICY=PASSIVE);
/// - the same with cache lines that cross the cores every step, as the solver's do: a step in three phases with a
///   barrier between (drift, pair walk, walls and kick), thread 1 writing lines in the first that thread 0 reads in
///   the second (the positions and motions of thread 1's particles that are partners of thread 0's rows), and thread
///   0 writing lines in the second that thread 1 reads in the third (the forces on them). Each written line was
///   last read by the other core, so it crosses twice a step.
/// Prints medians and ranges over several repetitions. Not a test: the figures depend on the machine.
#include <omp.h>
#include <sched.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include <CLI/CLI.hpp>

#include "bench/bench_common.hpp"
#include "bench/core_latency.hpp"
#include "solver/sim/team_barrier.hpp"

namespace {

using Clock = std::chrono::steady_clock;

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

/// The same with the barrier the solver's time step uses (sim/team_barrier.hpp), spinning whatever OMP_WAIT_POLICY.
double team_barrier_ns(long count) {
  double s = 0;
  dd::TeamBarrier barrier(true);
  barrier.reset(2);
#pragma omp parallel num_threads(2)
  {
    const int t = omp_get_thread_num();
    barrier.wait(t);
    const auto t0 = Clock::now();
    for (long i = 0; i < count; ++i) barrier.wait(t);
    if (t == 0) s = std::chrono::duration<double>(Clock::now() - t0).count();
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

/// Private work: multiply-adds over an array the thread owns, `passes` times; returns a value so that the compiler
/// keeps it. Not inlined, and with a compiler barrier: otherwise the compiler may see that it reads memory only and
/// merge the calls of one step into one (it did, in the one-thread loop of lockstep_crossing without lines).
__attribute__((noinline)) double private_work(std::vector<double>& a, long passes) {
  asm volatile("" ::: "memory");
  double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
  for (long p = 0; p < passes; ++p)
    for (std::size_t i = 0; i + 3 < a.size(); i += 4) {
      s0 = s0 * 0.999 + a[i];
      s1 = s1 * 0.999 + a[i + 1];
      s2 = s2 * 0.999 + a[i + 2];
      s3 = s3 * 0.999 + a[i + 3];
    }
  return (s0 + s1) + (s2 + s3);
}

struct Lockstep {
  double alone_us, pair_us, busy_us[2];  // per step
};

/// Thread t's share of a lockstep result: its busy time and (thread 0) the time of a step, us.
void record(Lockstep& r, int t, double busy_s, double total_s, long steps) {
  r.busy_us[t] = busy_s / static_cast<double>(steps) * 1e6;
  if (t == 0) r.pair_us = total_s / static_cast<double>(steps) * 1e6;
}

/// `steps` steps of `passes` of private work: by one thread alone, then by two threads with a barrier each step.
Lockstep lockstep(std::size_t words, long passes, long steps) {
  Lockstep r{};
  volatile double sink = 0;
  {
    std::vector<double> a(words, 1.0);
    const auto t0 = Clock::now();
    for (long k = 0; k < steps; ++k) sink = sink + private_work(a, passes);
    r.alone_us = std::chrono::duration<double>(Clock::now() - t0).count() / static_cast<double>(steps) * 1e6;
  }
  dd::TeamBarrier barrier;  // the solver's (spinning unless OMP_WAIT_POLICY=PASSIVE)
  barrier.reset(2);
#pragma omp parallel num_threads(2)
  {
    const int t = omp_get_thread_num();
    std::vector<double> a(words, 1.0);  // allocated and first touched by its thread
    double busy = 0, local = 0;
    barrier.wait(t);
    const auto t0 = Clock::now();
    for (long k = 0; k < steps; ++k) {
      const auto b0 = Clock::now();
      local += private_work(a, passes);
      busy += std::chrono::duration<double>(Clock::now() - b0).count();
      barrier.wait(t);
    }
    record(r, t, busy, std::chrono::duration<double>(Clock::now() - t0).count(), steps);
#pragma omp critical
    sink = sink + local;
  }
  return r;
}

/// One cache line of the crossing arrays.
struct alignas(64) Line {
  double v[8];
};

/// `steps` steps of three phases, a barrier between them, `passes` of private work a phase per thread; thread 1
/// writes `lines_each_way` lines of `x` in phase 1 and thread 0 reads them in phase 2, thread 0 writes as many of
/// `y` in phase 2 and thread 1 reads them in phase 3. Alone: one thread does one thread's private work and all the
/// line writes and reads (which then stay in its cache).
Lockstep lockstep_crossing(std::size_t words, long passes, long steps, std::size_t lines_each_way) {
  Lockstep r{};
  volatile double sink = 0;
  std::vector<Line> x(std::max<std::size_t>(lines_each_way, 1)), y(x.size());
  auto write = [](std::vector<Line>& v, std::size_t n, double value) {
    for (std::size_t l = 0; l < n; ++l) v[l].v[0] = value + static_cast<double>(l);
  };
  auto read = [](const std::vector<Line>& v, std::size_t n) {
    double s = 0;
    for (std::size_t l = 0; l < n; ++l) s += v[l].v[0];
    return s;
  };
  {
    std::vector<double> a(words, 1.0);
    const auto t0 = Clock::now();
    for (long k = 0; k < steps; ++k) {
      double s = private_work(a, passes);
      write(x, lines_each_way, static_cast<double>(k));
      s += private_work(a, passes) + read(x, lines_each_way);
      write(y, lines_each_way, static_cast<double>(k));
      s += private_work(a, passes) + read(y, lines_each_way);
      sink = sink + s;
    }
    r.alone_us = std::chrono::duration<double>(Clock::now() - t0).count() / static_cast<double>(steps) * 1e6;
  }
  dd::TeamBarrier barrier;
  barrier.reset(2);
#pragma omp parallel num_threads(2)
  {
    const int t = omp_get_thread_num();
    std::vector<double> a(words, 1.0);
    double busy = 0, local = 0;
    barrier.wait(t);
    const auto t0 = Clock::now();
    for (long k = 0; k < steps; ++k) {
      auto b0 = Clock::now();
      local += private_work(a, passes);
      if (t == 1) write(x, lines_each_way, static_cast<double>(k));
      busy += std::chrono::duration<double>(Clock::now() - b0).count();
      barrier.wait(t);
      b0 = Clock::now();
      local += private_work(a, passes);
      if (t == 0) {
        local += read(x, lines_each_way);
        write(y, lines_each_way, static_cast<double>(k));
      }
      busy += std::chrono::duration<double>(Clock::now() - b0).count();
      barrier.wait(t);
      b0 = Clock::now();
      local += private_work(a, passes);
      if (t == 1) local += read(y, lines_each_way);
      busy += std::chrono::duration<double>(Clock::now() - b0).count();
    }
    record(r, t, busy, std::chrono::duration<double>(Clock::now() - t0).count(), steps);
#pragma omp critical
    sink = sink + local;
  }
  return r;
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
  double work_kib = 32;
  app.add_option("--reps", reps, "repetitions of each measurement")->check(CLI::Range(1, 1000));
  app.add_option("--cpu-a", cpu_a, "first CPU of the ping-pong")->check(CLI::NonNegativeNumber);
  app.add_option("--cpu-b", cpu_b, "second CPU of the ping-pong")->check(CLI::NonNegativeNumber);
  app.add_option("--trips", trips, "round trips per repetition")->check(CLI::Range(1000L, 1'000'000'000L));
  app.add_option("--work-kib", work_kib, "lockstep: each thread's private array, KiB")->check(CLI::Range(1.0, 1e7));
  std::vector<double> step_us{50, 500};
  app.add_option("--step-us", step_us, "lockstep: one thread's work a step, us (small's 2-thread step: about 35)")
      ->check(CLI::Range(1.0, 1e5));
  std::vector<std::size_t> crossing_lines{0, 64, 128, 256, 512};
  app.add_option("--crossing-lines", crossing_lines, "lockstep with crossing lines: lines each way, the first 0")
      ->check(CLI::Range(std::size_t{0}, std::size_t{1} << 20));
  CLI11_PARSE(app, argc, argv);
  if (crossing_lines.empty() || crossing_lines.front() != 0) {
    std::fprintf(stderr, "bench_core_latency: --crossing-lines must start with 0 (the baseline of the extra time)\n");
    return 1;
  }
  cpu_set_t allowed;
  sched_getaffinity(0, sizeof allowed, &allowed);
  auto usable = [&](int cpu) { return cpu < CPU_SETSIZE && CPU_ISSET(cpu, &allowed); };
  if (cpu_a == cpu_b || !usable(cpu_a) || !usable(cpu_b)) {
    std::fprintf(stderr, "bench_core_latency: --cpu-a %d and --cpu-b %d must be two distinct CPUs this process may use "
                 "(%d of them)\n", cpu_a, cpu_b, CPU_COUNT(&allowed));
    return 1;
  }
  std::vector<double> lat, bar, team, reg;
  // The ping-pong first: with OMP_WAIT_POLICY=ACTIVE, OpenMP's idle threads spin after a region, and one sharing
  // cpu_b with the partner thread doubles the latency measured.
  for (int r = 0; r < reps; ++r) lat.push_back(dd::bench::one_way_ns(cpu_a, cpu_b, trips));
  for (int r = 0; r < reps; ++r) {
    bar.push_back(barrier_ns(barriers));
    team.push_back(team_barrier_ns(barriers));
    reg.push_back(region_ns(regions));
  }
  std::printf("OMP_WAIT_POLICY=%s, %d repetitions, CPUs %d and %d\n\n", std::getenv("OMP_WAIT_POLICY") ?
              std::getenv("OMP_WAIT_POLICY") : "(default)", reps, cpu_a, cpu_b);
  std::printf("| what | median, ns | range, ns |\n|---|---|---|\n");
  report("cache line, one way between the two CPUs", lat);
  report("OpenMP barrier, 2 threads", bar);
  report("dd::TeamBarrier (the solver's time step), 2 threads", team);
  report("empty parallel region, 2 threads (fork and join)", reg);

  // Lockstep at the step lengths asked for (default about 50 and 500 us of one thread's work), calibrated here.
  const auto words = static_cast<std::size_t>(work_kib * 1024 / sizeof(double));
  std::printf("\nlockstep: equal private work on 2 threads (%.0f KiB each), a barrier each step, against 1 thread "
              "alone (%d repetitions)\n\n", work_kib, reps);
  std::printf("| step alone, us | steps | 2 threads, us/step | efficiency: median (range) | busy thread 0 / 1, us/step "
              "|\n|---|---|---|---|---|\n");
  std::vector<double> a(words, 1.0);
  const auto c0 = Clock::now();
  volatile double sink = private_work(a, 20);
  const double pass_us = std::chrono::duration<double>(Clock::now() - c0).count() / 20 * 1e6;
  (void)sink;
  for (double target_us : step_us) {
    const long passes = std::max(1L, static_cast<long>(target_us / pass_us));
    const long steps = static_cast<long>(2e6 / target_us);  // about 2 s of work alone per repetition
    std::vector<double> alone, pair, eff, b0, b1;
    for (int r = 0; r < reps; ++r) {
      const Lockstep l = lockstep(words, passes, steps);
      alone.push_back(l.alone_us);
      pair.push_back(l.pair_us);
      eff.push_back(l.alone_us / l.pair_us);
      b0.push_back(l.busy_us[0]);
      b1.push_back(l.busy_us[1]);
    }
    const auto [lo, hi] = std::minmax_element(eff.begin(), eff.end());
    using dd::bench::median;
    std::printf("| %.0f | %ld | %.1f | %.3f (%.3f-%.3f) | %.1f / %.1f |\n", median(alone), steps, median(pair),
                median(eff), *lo, *hi, median(b0), median(b1));
  }

  // With lines crossing the cores: three phases a step, each a third of the step's private work.
  std::printf("\nlockstep with crossing lines: three phases and two barriers a step; the lines go one way in the "
              "second phase and back in the third, each crossing twice a step (%d repetitions)\n\n", reps);
  std::printf("| step alone, us | lines each way | 2 threads, us/step | efficiency: median (range) | extra us/step "
              "against no lines | ns per crossing |\n|---|---|---|---|---|---|\n");
  for (double target_us : step_us) {
    const long passes = std::max(1L, static_cast<long>(target_us / 3 / pass_us));
    const long steps = static_cast<long>(0.5e6 / target_us);  // about 0.5 s of work alone per repetition
    double pair_without = 0;
    for (std::size_t lines : crossing_lines) {
      std::vector<double> alone, pair, eff;
      for (int r = 0; r < reps; ++r) {
        const Lockstep l = lockstep_crossing(words, passes, steps, lines);
        alone.push_back(l.alone_us);
        pair.push_back(l.pair_us);
        eff.push_back(l.alone_us / l.pair_us);
      }
      const auto [lo, hi] = std::minmax_element(eff.begin(), eff.end());
      using dd::bench::median;
      const double p = median(pair);
      if (lines == crossing_lines.front()) pair_without = p;
      const double extra = p - pair_without;
      // Each line crosses twice a step (written by one core after the other read it, then read by the other).
      const double per = lines > 0 ? extra * 1e3 / (4.0 * static_cast<double>(lines)) : 0.0;
      std::printf("| %.0f | %zu | %.1f | %.3f (%.3f-%.3f) | %.1f | %.0f |\n", median(alone), lines, p, median(eff),
                  *lo, *hi, extra, per);
    }
  }
  return 0;
}
