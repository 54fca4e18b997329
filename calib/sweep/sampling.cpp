#include "calib/sweep/sampling.hpp"

#include <algorithm>
#include <numeric>
#include <random>

#include "calib/errors.hpp"

namespace dd::calib {

std::vector<std::vector<double>> latin_hypercube(int n, int d, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<std::vector<double>> pts(n, std::vector<double>(d));
  std::vector<int> perm(n);
  for (int k = 0; k < d; ++k) {
    std::iota(perm.begin(), perm.end(), 0);
    std::shuffle(perm.begin(), perm.end(), rng);
    for (int i = 0; i < n; ++i) pts[i][k] = (perm[i] + u(rng)) / n;
  }
  return pts;
}

namespace {

struct JoeKuo {
  unsigned s, a;
  unsigned m[5];
};
/// new-joe-kuo-6.21201, dimensions 2..10 (dimension 1 is the van der Corput sequence).
constexpr JoeKuo kDirections[] = {{1, 0, {1}},          {2, 1, {1, 3}},        {3, 1, {1, 3, 1}},
                                  {3, 2, {1, 1, 1}},    {4, 1, {1, 1, 3, 3}},  {4, 4, {1, 3, 5, 13}},
                                  {5, 2, {1, 1, 5, 5, 17}}, {5, 4, {1, 1, 5, 5, 5}}, {5, 7, {1, 1, 7, 11, 19}}};
constexpr int kBits = 32;

std::vector<std::uint32_t> direction_numbers(int dim) {
  std::vector<std::uint32_t> v(kBits + 1);
  if (dim == 0) {
    for (int k = 1; k <= kBits; ++k) v[k] = 1u << (kBits - k);
    return v;
  }
  const JoeKuo& jk = kDirections[dim - 1];
  const unsigned s = jk.s;
  for (unsigned k = 1; k <= s && k <= kBits; ++k) v[k] = jk.m[k - 1] << (kBits - k);
  for (unsigned k = s + 1; k <= kBits; ++k) {
    v[k] = v[k - s] ^ (v[k - s] >> s);
    for (unsigned q = 1; q < s; ++q) v[k] ^= ((jk.a >> (s - 1 - q)) & 1u) * v[k - q];
  }
  return v;
}

}  // namespace

std::vector<std::vector<double>> sobol(int n, int d, std::uint64_t seed) {
  if (d > kSobolMaxDim) throw InputError("", "Sobol designs support at most " + std::to_string(kSobolMaxDim) + " range axes");
  std::vector<std::vector<double>> pts(n, std::vector<double>(d));
  std::mt19937_64 rng(seed);
  for (int k = 0; k < d; ++k) {
    const auto v = direction_numbers(k);
    const std::uint32_t shift = seed ? static_cast<std::uint32_t>(rng()) : 0u;
    std::uint32_t x = 0;
    for (int i = 0; i < n; ++i) {
      if (i > 0) {
        // Gray-code update: flip the direction number of the lowest zero bit of i - 1.
        int c = 1;
        for (std::uint32_t b = static_cast<std::uint32_t>(i - 1); b & 1u; b >>= 1) ++c;
        x ^= v[c];
      }
      pts[i][k] = double(x ^ shift) / 4294967296.0;
    }
  }
  return pts;
}

}  // namespace dd::calib
