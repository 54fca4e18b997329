/// bench_isa: the batch contact kernel's instruction sets (SSE2, AVX2, AVX-512; contact/contact_batch.hpp) on
/// identical work, interleaved. One copy of a settled bed per instruction set advances in chunks of 100 steps,
/// the copies taking turns, so a drift of the machine's speed (large on shared VMs) falls on all of them alike.
/// Prints the median seconds per chunk, the ratio against SSE2 and whether the copies stayed bit-identical.
/// Usage: bench_isa [--count 10000] [--threads 1] [--rounds 20]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "bench/bench_common.hpp"
#include "solver/contact/contact_batch.hpp"

using dd::bench::median;

int main(int argc, char** argv) {
  long count = 10000, threads = 1, rounds = 20;
  for (int a = 1; a + 1 < argc; a += 2) {
    if (!std::strcmp(argv[a], "--count")) count = std::atol(argv[a + 1]);
    else if (!std::strcmp(argv[a], "--threads")) threads = std::atol(argv[a + 1]);
    else if (!std::strcmp(argv[a], "--rounds")) rounds = std::atol(argv[a + 1]);
    else {
      std::fprintf(stderr, "bench_isa: unknown option %s\n", argv[a]);
      return 2;
    }
  }
  if (count < 100 || threads < 1 || rounds < 1) {
    std::fprintf(stderr, "bench_isa: --count >= 100, --threads >= 1 and --rounds >= 1 required\n");
    return 2;
  }
  using dd::contact::BatchIsa;
  std::vector<BatchIsa> isas;
  for (BatchIsa isa : {BatchIsa::kSse2, BatchIsa::kAvx2, BatchIsa::kAvx512})
    if (dd::contact::batch_isa_supported(isa)) isas.push_back(isa);

  // The packing of bench_solver at its default settling time.
  const dd::Simulation bed = dd::bench::settled_bench_bed(count, 0.06);
  dd::SimulationSetup st = bed.setup();
  st.threads = static_cast<int>(threads);
  std::vector<dd::Simulation> sims;
  for (std::size_t k = 0; k < isas.size(); ++k) sims.emplace_back(st, bed.particles());

  std::printf("# bench_isa: %ld particles, %ld thread(s), %ld rounds of 100 steps per instruction set, interleaved\n",
              count, threads, rounds);
  std::vector<std::vector<double>> secs(isas.size());
  for (long r = 0; r < rounds; ++r) {
    for (std::size_t k = 0; k < isas.size(); ++k) {
      dd::contact::force_batch_isa(isas[k]);
      const auto t0 = std::chrono::steady_clock::now();
      sims[k].run_steps(100);
      secs[k].push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
  }
  dd::contact::force_batch_isa(std::nullopt);
  bool identical = true;
  for (std::size_t k = 1; k < sims.size(); ++k)
    for (std::size_t i = 0; i < static_cast<std::size_t>(count); ++i)
      identical = identical && sims[k].particles().x[i] == sims[0].particles().x[i] &&
                  sims[k].particles().w[i] == sims[0].particles().w[i];
  std::printf("%8s %16s %12s %12s %12s\n", "isa", "median s/100 st", "min", "max", "vs sse2");
  const double base = median(secs[0]);
  for (std::size_t k = 0; k < isas.size(); ++k)
    std::printf("%8s %16.5f %12.5f %12.5f %12.3f\n", dd::contact::to_string(isas[k]), median(secs[k]),
                *std::min_element(secs[k].begin(), secs[k].end()), *std::max_element(secs[k].begin(), secs[k].end()),
                median(secs[k]) / base);
  std::printf("positions and angular velocities bit-identical across instruction sets: %s\n",
              identical ? "yes" : "NO");
  return identical ? 0 : 1;
}
