// The neighbour-list rebuild (solver/sim/neighbor_list.cpp): the list holds exactly the pairs within the cutoff
// (against a brute-force search), the particle order and the list do not depend on the thread count (the parallel
// counting sort is stable), the contact history follows the particles it belongs to, and the thread split covers
// every row once; in each row the entries in contact come first.
#include <catch2/catch.hpp>

#include <random>
#include <set>
#include <utility>

#include "solver/sim/neighbor_list.hpp"

using namespace dd;

namespace {

constexpr double kSkin = 0.3e-3;  // m

/// Random spheres (radii 1-1.2 mm) in a 40 x 30 x 20 mm box: about 6 % solid, so many cells hold several.
Particles random_particles(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(0.0, 0.04), uy(0.0, 0.03), uz(0.0, 0.02), ur(1.0e-3, 1.2e-3);
  Particles p;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 x(ux(rng), uy(rng), uz(rng));
    p.add(static_cast<std::int64_t>(i), x, ur(rng), 2500.0);
  }
  return p;
}

const DomainBox kDomain{Vec3(-0.01, -0.01, -0.01), Vec3(0.05, 0.04, 0.03)};
constexpr double kCell = 2 * 1.2e-3 + kSkin;

/// Pairs (by particle id, smaller first) that the list holds.
std::set<std::pair<std::int64_t, std::int64_t>> listed_pairs(const Particles& p, const NeighborList& nl) {
  std::set<std::pair<std::int64_t, std::int64_t>> out;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (auto k = nl.offsets[i]; k < nl.offsets[i + 1]; ++k) {
      const auto j = static_cast<std::size_t>(nl.neighbors[static_cast<std::size_t>(k)]);
      out.emplace(std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j]));
    }
  return out;
}

}  // namespace

TEST_CASE("neighbour list: exactly the pairs within r_i + r_j + skin, each once", "[neighbor]") {
  Particles p = random_particles(3000, 7);
  std::set<std::pair<std::int64_t, std::int64_t>> expected;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double cut = p.radius[i] + p.radius[j] + kSkin;
      if ((p.x[i] - p.x[j]).squaredNorm() < cut * cut) expected.emplace(p.id[i], p.id[j]);
    }
  REQUIRE(expected.size() > 1000);  // the test has pairs to find
  for (int threads : {1, 2, 3}) {
    Particles q = p;
    NeighborList nl;
    rebuild_neighbor_list(q, nl, kCell, kDomain, kSkin, threads);
    CHECK(listed_pairs(q, nl) == expected);
    CHECK(nl.neighbors.size() == expected.size());  // no pair twice
    for (std::size_t i = 0; i < q.size(); ++i)       // half list: partner index above the row
      for (auto k = nl.offsets[i]; k < nl.offsets[i + 1]; ++k) CHECK(nl.neighbors[static_cast<std::size_t>(k)] > static_cast<std::int32_t>(i));
  }
}

TEST_CASE("neighbour list: order, list and carried history are the same at 1, 2, 3 and 4 threads", "[neighbor]") {
  const Particles p0 = random_particles(2500, 11);
  Particles ref = p0;
  NeighborList ref_list;
  NeighborScratch ref_scratch;
  rebuild_neighbor_list(ref, ref_list, kCell, kDomain, kSkin, 1, false, &ref_scratch);
  // Give every third entry a history tagged with its pair's ids, move the particles a little, and rebuild: the
  // history must follow the pair whatever the new order.
  auto tag = [](std::int64_t a, std::int64_t b) { return Vec3(1e-6 * static_cast<double>(a), 1e-6 * static_cast<double>(b), 1.0); };
  auto seed_history = [&](Particles& q, NeighborList& nl) {
    for (std::size_t i = 0; i < q.size(); ++i)
      for (auto k = nl.offsets[i]; k < nl.offsets[i + 1]; ++k) {
        const auto e = static_cast<std::size_t>(k);
        const auto j = static_cast<std::size_t>(nl.neighbors[e]);
        if ((q.id[i] + q.id[j]) % 3 == 0) nl.history[e].shear = tag(q.id[i], q.id[j]);
      }
  };
  auto jiggle = [](Particles& q) {
    for (std::size_t i = 0; i < q.size(); ++i) q.x[i] += Vec3(0.05e-3, -0.03e-3, 0.02e-3) * (q.id[i] % 5 - 2.0) / 2.0;
  };
  seed_history(ref, ref_list);
  jiggle(ref);
  rebuild_neighbor_list(ref, ref_list, kCell, kDomain, kSkin, 1, false, &ref_scratch);

  std::size_t carried = 0;
  for (std::size_t i = 0; i < ref.size(); ++i)
    for (auto k = ref_list.offsets[i]; k < ref_list.offsets[i + 1]; ++k) {
      const auto e = static_cast<std::size_t>(k);
      const auto j = static_cast<std::size_t>(ref_list.neighbors[e]);
      const Vec3& s = ref_list.history[e].shear;
      if (!ref_list.history[e].nonzero()) continue;
      ++carried;
      // Stored from the row with the smaller index; the carried value is the tag of (row, partner) or its flip.
      const Vec3 t = tag(ref.id[i], ref.id[j]), tf = -tag(ref.id[j], ref.id[i]);
      CHECK(((s - t).norm() < 1e-15 || (s - tf).norm() < 1e-15));
      CHECK((ref.id[i] + ref.id[j]) % 3 == 0);
    }
  CHECK(carried > 200);
  // In each row the entries with history (pairs in contact) come first, then those without.
  std::size_t mixed_rows = 0;
  bool grouped = true;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    bool seen_apart = false, seen_live = false;
    for (auto k = ref_list.offsets[i]; k < ref_list.offsets[i + 1]; ++k) {
      const bool live = ref_list.history[static_cast<std::size_t>(k)].nonzero();
      CHECK(ref_list.live[static_cast<std::size_t>(k)] == (live ? 1 : 0));
      if (live && seen_apart) grouped = false;
      seen_apart |= !live;
      seen_live |= live;
    }
    mixed_rows += seen_apart && seen_live;
  }
  CHECK(grouped);
  CHECK(mixed_rows > 100);  // rows with both kinds, where the order is not trivial

  for (int threads : {2, 3, 4}) {
    Particles q = p0;
    NeighborList nl;
    NeighborScratch sc;
    rebuild_neighbor_list(q, nl, kCell, kDomain, kSkin, threads, false, &sc);
    seed_history(q, nl);
    jiggle(q);
    rebuild_neighbor_list(q, nl, kCell, kDomain, kSkin, threads, false, &sc);
    CHECK(q.id == ref.id);  // the same permutation
    CHECK(q.x == ref.x);
    CHECK(nl.offsets == ref_list.offsets);
    CHECK(nl.neighbors == ref_list.neighbors);
    bool same_history = nl.history.size() == ref_list.history.size();
    for (std::size_t e = 0; same_history && e < nl.history.size(); ++e)
      same_history = nl.history[e].shear == ref_list.history[e].shear && nl.live[e] == ref_list.live[e];
    CHECK(same_history);
    // The thread split: `threads` ranges that cover the rows once, in order.
    REQUIRE(nl.thread_rows.size() == static_cast<std::size_t>(threads) + 1);
    CHECK(nl.thread_rows.front() == 0);
    CHECK(nl.thread_rows.back() == q.size());
    for (int u = 0; u < threads; ++u) CHECK(nl.thread_rows[static_cast<std::size_t>(u)] <= nl.thread_rows[static_cast<std::size_t>(u) + 1]);
  }
}

TEST_CASE("thread split by cost: equal shares of a uniform cost, any block layout", "[neighbor]") {
  // 12 rows of cost 1 in 3 blocks of 4 (prefix within each block), split in 4 parts: 3 rows each.
  std::vector<std::int64_t> cost(13, 0);
  for (std::size_t i = 0; i < 12; ++i) cost[i + 1] = static_cast<std::int64_t>(i % 4) + 1;
  const std::vector<std::int64_t> block_sum{4, 4, 4};
  std::vector<std::size_t> rows;
  split_rows_by_cost(cost.data(), block_sum.data(), 12, 3, 4, rows);
  CHECK(rows == std::vector<std::size_t>{0, 3, 6, 9, 12});
  // One expensive row (cost 9 of 18) at the start: the first half (9) ends just after it.
  std::vector<std::int64_t> c2(11, 0);
  for (std::size_t i = 0; i < 10; ++i) c2[i + 1] = c2[i] + (i == 0 ? 9 : 1);
  const std::vector<std::int64_t> one_block{c2[10]};
  split_rows_by_cost(c2.data(), one_block.data(), 10, 1, 2, rows);
  CHECK(rows == std::vector<std::size_t>{0, 1, 10});
}
