/// bench_solver: particle-steps per second of dd::Simulation on settled cohesive packings (the paper's models:
/// Hertz, tangential history, SJKR CED 7e5, EPSD2 mu_r 0.3, mu 0.5, E 1e8, radius 2.4-3 mm) in a box with
/// gravity, at several thread counts; medians of repetitions and the parallel efficiency.
/// Usage: bench_solver [--counts 10000,50000] [--threads 1,2] [--steps 500] [--reps 5] [--settle-s 0.05] [--csv FILE]
///                     [--capillary-gamma N_M]  (timed runs with capillary bridges, phi 0.01, theta 0; default off)
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "bench/bench_common.hpp"

namespace {

std::vector<long> parse_list(const char* s) {
  std::vector<long> v;
  std::stringstream ss(s);
  std::string t;
  while (std::getline(ss, t, ',')) v.push_back(std::atol(t.c_str()));
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<long> counts = {10000, 50000}, threads = {1, 2};
  long steps = 500, reps = 5;
  double settle_s = 0.06;  // free fall onto the floor, then a third of it damped
  std::string csv;
  double capillary_gamma = 0.0;  // candidate extension: 0 = off (the paper's models)
  for (int a = 1; a + 1 < argc; a += 2) {
    if (!std::strcmp(argv[a], "--counts")) counts = parse_list(argv[a + 1]);
    else if (!std::strcmp(argv[a], "--threads")) threads = parse_list(argv[a + 1]);
    else if (!std::strcmp(argv[a], "--steps")) steps = std::atol(argv[a + 1]);
    else if (!std::strcmp(argv[a], "--reps")) reps = std::atol(argv[a + 1]);
    else if (!std::strcmp(argv[a], "--csv")) csv = argv[a + 1];
    else if (!std::strcmp(argv[a], "--settle-s")) settle_s = std::atof(argv[a + 1]);
    else if (!std::strcmp(argv[a], "--capillary-gamma")) capillary_gamma = std::atof(argv[a + 1]);
    else {
      std::fprintf(stderr, "bench_solver: unknown option %s\n", argv[a]);
      return 2;
    }
  }
  std::ofstream out;
  if (!csv.empty()) {
    out.open(csv);
    out << "particles,threads,median_particle_steps_per_s,min,max,reps,steps,pairs\n";
  }
  std::printf("# bench_solver: Hertz + history + SJKR (CED 7e5) + EPSD2 (mu_r 0.3), mu 0.5, E 1e8, r 2.4-3 mm,\n"
              "# dt 1e-5 s; packing: jittered lattice (FCC) settled under gravity, then damped; medians of %ld runs of\n"
              "# %ld steps (noisy on a shared machine: min and max shown)\n", reps, steps);
  std::printf("%10s %8s %14s %14s %14s %10s %12s\n", "particles", "threads", "median p-st/s", "min", "max", "nbr pairs",
              "efficiency");
  for (long n : counts) {
    auto sim = dd::bench::settled_bench_bed(n, settle_s);
    const std::size_t pairs = sim.pair_count();
    double one_thread = 0;
    for (long t : threads) {
      // The same packing for every thread count: a fresh Simulation from the settled state.
      dd::SimulationSetup st = sim.setup();
      st.threads = static_cast<int>(t);
      st.capillary = dd::contact::capillary_constants(capillary_gamma > 0, capillary_gamma, 0.0, 0.01);
      std::vector<double> rates;
      for (long r = 0; r < reps; ++r) {
        dd::Simulation s(st, sim.particles());
        const auto t0 = std::chrono::steady_clock::now();
        s.run_steps(steps);
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        rates.push_back(static_cast<double>(n) * steps / wall);
      }
      const double med = dd::bench::median(rates);
      if (t == 1) one_thread = med;
      const double eff = one_thread > 0 ? med / (one_thread * t) : 0.0;
      std::printf("%10ld %8ld %14.4g %14.4g %14.4g %10zu %12s\n", n, t, med,
                  *std::min_element(rates.begin(), rates.end()), *std::max_element(rates.begin(), rates.end()), pairs,
                  one_thread > 0 ? (std::to_string(eff).substr(0, 5)).c_str() : "-");
      std::fflush(stdout);
      if (out) out << n << "," << t << "," << med << "," << *std::min_element(rates.begin(), rates.end()) << ","
                   << *std::max_element(rates.begin(), rates.end()) << "," << reps << "," << steps << "," << pairs
                   << "\n";
    }
  }
  return 0;
}
