#pragma once
/// Space-filling designs on the unit cube: Latin hypercube and Sobol (Joe & Kuo 2008 direction numbers,
/// up to 10 dimensions), both seeded and reproducible.
#include <cstdint>
#include <vector>

namespace dd::calib {

constexpr int kSobolMaxDim = 10;

/// n points in [0,1)^d; each dimension has exactly one point in each of the n strata [k/n, (k+1)/n).
std::vector<std::vector<double>> latin_hypercube(int n, int d, std::uint64_t seed);
/// First n points of the d-dimensional Sobol sequence (point 0 included), with a seeded random digital shift
/// (seed 0: no shift). Throws InputError for d > kSobolMaxDim.
std::vector<std::vector<double>> sobol(int n, int d, std::uint64_t seed);

}  // namespace dd::calib
