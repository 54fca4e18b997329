/// How fast each CPU runs right now: a fixed piece of floating-point work (eight independent multiply-add chains in
/// the first-level cache, nothing shared) timed on each CPU in turn, the others idle.
///
/// Why: on the development VM each vCPU switches, for seconds to minutes at a time, between two speeds about 1.6x
/// apart on this work (about 1.4x on the solver's step), independently of the other, most likely as the host's
/// other hyperthread of the same physical core is idle or busy. A 2-thread run with one vCPU slow then takes the
/// slow one's time whatever the code does, and its efficiency against a 1-thread run on a fast vCPU is about 0.7.
/// bench/side_by_side.sh calls this around each timed run (`--once`) to tell even repetitions from uneven ones.
///
/// The same VM has a second state that this work does not see: the one-way latency of a cache line between the two
/// vCPUs is about 50-105 ns at some times and 230-280 ns at others (where the host put them, most likely), and
/// small.toml's 2-thread run took 0.45 s in the first and 0.60-0.62 s in the second with both vCPUs fast on this
/// work. So each round also times that latency between the first two CPUs (`--once-latency` alone, for scripts).
///
/// Prints per round the milliseconds on each CPU and the latency, then per CPU the median and range, and the
/// rounds in which the CPUs differed by more than `--uneven`. Not a test: the figures depend on the machine and the
/// moment.
#include <sched.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "bench/bench_common.hpp"
#include "bench/core_latency.hpp"

namespace {

using Clock = std::chrono::steady_clock;

/// The fixed work: `millions` x 10^6 iterations of eight chains; ms. The chains go through memory each iteration
/// (the asm's memory clobber: a store and a load per chain, forwarded in the first-level cache), which is what shows
/// the slow state: with the chains kept in registers the same work ran at one speed in every state (about 19 ms for
/// 10 x 10^6 while this version took 47 or 77). Not inlined, so the compiler cannot fold rounds together.
[[gnu::noinline]] double kernel_ms(long millions) {
  double x[8] = {1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7};
  const auto t0 = Clock::now();
  for (long i = 0; i < millions * 1'000'000L; ++i) {
    for (double& v : x) v = v * 0.9999999 + 1e-7;
    asm volatile("" : : "r"(x) : "memory");
  }
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  volatile double sink = x[0];
  (void)sink;
  return ms;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The speed of each CPU now: fixed floating-point work timed on each CPU in turn"};
  int rounds = 10;
  double interval_s = 1.0, uneven = 0.15;
  long millions = 10;
  bool once = false, once_latency = false;
  long trips = 20'000;
  app.add_option("--rounds", rounds, "rounds (each CPU once a round)")->check(CLI::Range(1, 100000));
  app.add_option("--interval-s", interval_s, "pause between rounds, s")->check(CLI::Range(0.0, 3600.0));
  app.add_option("--work", millions, "work per CPU and round, 10^6 iterations (10: about 50 ms here)")
      ->check(CLI::Range(1L, 100000L));
  app.add_option("--uneven", uneven, "a round is uneven when its slowest CPU takes more than 1 + this of the fastest")
      ->check(CLI::Range(0.0, 10.0));
  app.add_flag("--once", once, "one round, one line: the ms of each CPU (for scripts)");
  app.add_flag("--once-latency", once_latency,
               "one line: the one-way latency of a cache line between the first two CPUs, ns (for scripts)");
  app.add_option("--trips", trips, "round trips of each latency check (20,000: about 4-10 ms here)")
      ->check(CLI::Range(100L, 100'000'000L));
  CLI11_PARSE(app, argc, argv);

  cpu_set_t allowed;
  sched_getaffinity(0, sizeof allowed, &allowed);
  std::vector<int> cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &allowed)) cpus.push_back(c);
  if (once) rounds = 1;
  const bool pair = cpus.size() >= 2;
  if (once_latency) {
    if (!pair) {
      std::fprintf(stderr, "bench_cpu_speed: --once-latency needs two CPUs; this process may use %zu\n", cpus.size());
      return 1;
    }
    std::printf("%.0f\n", dd::bench::one_way_ns(cpus[0], cpus[1], trips));
    return 0;
  }

  std::vector<std::vector<double>> ms(cpus.size());
  std::vector<double> spread;  // slowest / fastest per round
  std::vector<double> latency_ns;  // first two CPUs, per round
  int uneven_rounds = 0;
  if (!once) {
    std::printf("%zu CPUs, %d rounds %.1f s apart, %ld x 10^6 iterations per CPU and round\n\n| round |", cpus.size(),
                rounds, interval_s, millions);
    for (int c : cpus) std::printf(" CPU %d, ms |", c);
    std::printf(" slowest / fastest |");
    if (pair) std::printf(" CPU %d-%d one way, ns |", cpus[0], cpus[1]);
    std::printf("\n|---|");
    for (std::size_t k = 0; k < cpus.size(); ++k) std::printf("---|");
    std::printf(pair ? "---|---|\n" : "---|\n");
  }
  for (int r = 0; r < rounds; ++r) {
    if (r > 0) std::this_thread::sleep_for(std::chrono::duration<double>(interval_s));
    std::vector<double> now;
    for (std::size_t k = 0; k < cpus.size(); ++k) {
      if (!dd::bench::pin_to(cpus[k])) {
        std::fprintf(stderr, "bench_cpu_speed: cannot run on CPU %d\n", cpus[k]);
        return 1;
      }
      now.push_back(kernel_ms(millions));
      ms[k].push_back(now.back());
    }
    const auto [lo, hi] = std::minmax_element(now.begin(), now.end());
    spread.push_back(*hi / *lo);
    if (spread.back() > 1.0 + uneven) ++uneven_rounds;
    if (once) {
      for (std::size_t k = 0; k < now.size(); ++k) std::printf(k ? " %.2f" : "%.2f", now[k]);
      std::printf("\n");
      return 0;
    }
    std::printf("| %d |", r + 1);
    for (double v : now) std::printf(" %.1f |", v);
    std::printf(" %.2f |", spread.back());
    if (pair) {
      latency_ns.push_back(dd::bench::one_way_ns(cpus[0], cpus[1], trips));
      std::printf(" %.0f |", latency_ns.back());
    }
    std::printf("\n");
  }
  std::printf("\n| CPU | median, ms | range, ms |\n|---|---|---|\n");
  for (std::size_t k = 0; k < cpus.size(); ++k) {
    const auto [lo, hi] = std::minmax_element(ms[k].begin(), ms[k].end());
    std::printf("| %d | %.1f | %.1f-%.1f |\n", cpus[k], dd::bench::median(ms[k]), *lo, *hi);
  }
  if (pair) {
    const auto [lo, hi] = std::minmax_element(latency_ns.begin(), latency_ns.end());
    std::printf("\none-way latency CPU %d-%d: median %.0f ns (%.0f-%.0f)\n", cpus[0], cpus[1],
                dd::bench::median(latency_ns), *lo, *hi);
  }
  std::printf("\nuneven rounds (slowest / fastest > %.2f): %d of %d; slowest / fastest median %.2f\n", 1.0 + uneven,
              uneven_rounds, rounds, dd::bench::median(spread));
  return 0;
}
