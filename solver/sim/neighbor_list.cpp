#include "sim/neighbor_list.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <omp.h>

#include "core/errors.hpp"

namespace dd {

void CellGrid::init(const DomainBox& box, double cell_size_m) {
  lo = box.lo;
  const Vec3 ext = box.hi - box.lo;
  // Cap the cell count: huge boxes get bigger cells, which stays correct (edge >= cutoff).
  cell_m = cell_size_m;
  for (;;) {
    nx = std::max(1, static_cast<int>(std::floor(ext.x() / cell_m)));
    ny = std::max(1, static_cast<int>(std::floor(ext.y() / cell_m)));
    nz = std::max(1, static_cast<int>(std::floor(ext.z() / cell_m)));
    if (cell_count() <= 4'000'000) break;
    cell_m *= 1.25;
  }
  // Stretch cells to fill the box exactly; they only grow.
  cell_m = std::max({ext.x() / nx, ext.y() / ny, ext.z() / nz});
}

std::int32_t CellGrid::cell_of(const Vec3& p) const {
  const Vec3 r = (p - lo) / cell_m;
  const int ix = std::min(nx - 1, std::max(0, static_cast<int>(r.x())));
  const int iy = std::min(ny - 1, std::max(0, static_cast<int>(r.y())));
  const int iz = std::min(nz - 1, std::max(0, static_cast<int>(r.z())));
  return (iz * ny + iy) * nx + ix;
}

namespace {

/// History of pair (a, b) in the old list (old indices), oriented from a to b; zero if absent.
contact::ContactHistory find_old(const NeighborList& old, std::int32_t a, std::int32_t b) {
  for (auto k = old.offsets[a]; k < old.offsets[a + 1]; ++k)
    if (old.neighbors[k] == b) return old.history[k];
  for (auto k = old.offsets[b]; k < old.offsets[b + 1]; ++k)
    if (old.neighbors[k] == a) return old.history[k].flipped();
  return {};
}

/// Bridge flag of pair (a, b) in the old list (old indices); 0 if absent. The flag has no orientation.
unsigned char find_old_bridge(const NeighborList& old, std::int32_t a, std::int32_t b) {
  if (old.bridge.size() != old.neighbors.size()) return 0;
  for (auto k = old.offsets[a]; k < old.offsets[a + 1]; ++k)
    if (old.neighbors[k] == b) return old.bridge[k];
  for (auto k = old.offsets[b]; k < old.offsets[b + 1]; ++k)
    if (old.neighbors[k] == a) return old.bridge[k];
  return 0;
}

[[noreturn]] void lost_particle(const Particles& p, std::size_t i, const DomainBox& d) {
  std::ostringstream os;
  os << "particle " << p.id[i] << " left the domain (position " << p.x[i].transpose() << " m, velocity "
     << p.v[i].transpose() << " m/s; domain " << d.lo.transpose() << " to " << d.hi.transpose()
     << " m): the run is unstable or a wall leaks";
  throw PhysicsError(os.str());
}

}  // namespace

void rebuild_neighbor_list(Particles& p, NeighborList& list, double cell_size_m, const DomainBox& domain,
                           double skin_m, int threads, bool bridges, NeighborScratch* scratch) {
  const std::size_t n = p.size();
  // Cells cover only the particles' bounding box, so a large, mostly empty domain costs nothing.
  DomainBox bounds{Vec3::Constant(1e300), Vec3::Constant(-1e300)};
  for (std::size_t i = 0; i < n; ++i) {
    if (!domain.contains(p.x[i])) lost_particle(p, i, domain);  // also catches NaN
    bounds.lo = bounds.lo.cwiseMin(p.x[i]);
    bounds.hi = bounds.hi.cwiseMax(p.x[i]);
  }
  if (n == 0) bounds = domain;
  bounds.hi += Vec3::Constant(1e-9 + 1e-9 * cell_size_m);
  CellGrid grid;
  grid.init(bounds, cell_size_m);
  std::vector<std::int32_t> cell(n);
  for (std::size_t i = 0; i < n; ++i) cell[i] = grid.cell_of(p.x[i]);
  // Counting sort by cell: neighbours in space become neighbours in memory.
  const auto ncell = static_cast<std::size_t>(grid.cell_count());
  std::vector<std::int32_t> start(ncell + 1, 0);
  for (std::size_t i = 0; i < n; ++i) ++start[cell[i] + 1];
  for (std::size_t c = 0; c < ncell; ++c) start[c + 1] += start[c];
  std::vector<std::int32_t> perm(n), fill(start.begin(), start.end() - 1);
  for (std::size_t i = 0; i < n; ++i) perm[fill[cell[i]]++] = static_cast<std::int32_t>(i);
  NeighborScratch local;
  NeighborScratch& sc = scratch ? *scratch : local;
  p.permute(perm, sc.particles, std::max(1, threads));
  std::vector<std::int32_t> sorted_cell(n);
  for (std::size_t k = 0; k < n; ++k) sorted_cell[k] = cell[perm[k]];

  NeighborList old = std::move(list);
  NeighborList& nl = list;
  nl = std::move(sc.spare);  // only its storage: every entry is written below
  nl.offsets.assign(n + 1, 0);
  if (!bridges) nl.bridge.clear();

  auto for_neighbors = [&](std::size_t i, auto&& visit) {
    const std::int32_t c = sorted_cell[i];
    const int ix = c % grid.nx, iy = (c / grid.nx) % grid.ny, iz = c / (grid.nx * grid.ny);
    for (int dz = -1; dz <= 1; ++dz) {
      const int z = iz + dz;
      if (z < 0 || z >= grid.nz) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        const int y = iy + dy;
        if (y < 0 || y >= grid.ny) continue;
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = ix + dx;
          if (x < 0 || x >= grid.nx) continue;
          const std::int32_t cc = (z * grid.ny + y) * grid.nx + x;
          for (std::int32_t j = std::max<std::int32_t>(start[cc], static_cast<std::int32_t>(i) + 1);
               j < start[cc + 1]; ++j) {
            const double cut = p.radius[i] + p.radius[j] + skin_m;
            if ((p.x[i] - p.x[j]).squaredNorm() < cut * cut) visit(j);
          }
        }
      }
    }
  };

  // One pass: each thread lists its contiguous block of rows into private arrays (with the carried-over history),
  // which are then concatenated in row order (the same list as counting first and filling second).
  const bool has_old = old.offsets.size() == n + 1;
  const int nt = std::max(1, threads);
  auto& part_nb = sc.part_nb;
  auto& part_h = sc.part_h;
  auto& part_b = sc.part_b;
  auto& part_l = sc.part_l;
  part_nb.resize(static_cast<std::size_t>(nt));
  part_h.resize(static_cast<std::size_t>(nt));
  part_b.resize(static_cast<std::size_t>(nt));
  part_l.resize(static_cast<std::size_t>(nt));
  for (std::size_t t = 0; t < static_cast<std::size_t>(nt); ++t) {
    part_nb[t].clear();
    part_h[t].clear();
    part_b[t].clear();
    part_l[t].clear();
  }
  std::vector<std::int64_t> part_base(static_cast<std::size_t>(nt), 0);
#pragma omp parallel num_threads(nt)
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const auto team = static_cast<std::size_t>(omp_get_num_threads());
    const std::size_t lo = n * t / team, hi = n * (t + 1) / team;
    auto& nb = part_nb[t];
    auto& hs = part_h[t];
    auto& bs = part_b[t];
    auto& ls = part_l[t];
    // The old list's density of entries per row is a good guess (saves the regrowth copies).
    const std::size_t guess = n > 0 ? old.neighbors.size() * (hi - lo) / n * 9 / 8 + 16 : 0;
    nb.reserve(guess);
    hs.reserve(guess);
    ls.reserve(guess);
    if (bridges) bs.reserve(guess);
    for (std::size_t i = lo; i < hi; ++i) {
      for_neighbors(i, [&](std::int32_t j) {
        nb.push_back(j);
        hs.push_back(has_old ? find_old(old, perm[i], perm[j]) : contact::ContactHistory{});
        ls.push_back(hs.back().nonzero() ? 1 : 0);
        if (bridges) bs.push_back(has_old ? find_old_bridge(old, perm[i], perm[j]) : 0);
      });
      nl.offsets[i + 1] = static_cast<std::int64_t>(nb.size());  // within the block; made global below
    }
#pragma omp barrier
#pragma omp single
    {
      std::int64_t entries = 0;
      for (std::size_t u = 0; u < static_cast<std::size_t>(nt); ++u) {
        part_base[u] = entries;
        entries += static_cast<std::int64_t>(part_nb[u].size());
      }
      const auto e = static_cast<std::size_t>(entries);
      nl.neighbors.resize(e);
      nl.history.resize(e);
      nl.live.resize(e);
      if (bridges) nl.bridge.resize(e);
    }  // the concatenation, each thread its block
    const std::int64_t base = part_base[t];
    for (std::size_t i = lo; i < hi; ++i) nl.offsets[i + 1] += base;
    std::copy(nb.begin(), nb.end(), nl.neighbors.begin() + base);
    std::copy(hs.begin(), hs.end(), nl.history.begin() + base);
    std::copy(ls.begin(), ls.end(), nl.live.begin() + base);
    if (bridges) std::copy(bs.begin(), bs.end(), nl.bridge.begin() + base);
  }

  // Rows split so that each thread gets about the same work: particles, entries, and the entries with history
  // (pairs in contact, which the kernel evaluates) weighted kContact more.
  constexpr std::int64_t kContact = 3;
  nl.thread_rows.assign(threads + 1, n);
  nl.thread_rows[0] = 0;
  if (threads > 1) {
    std::vector<std::int64_t> cost(n + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      std::int64_t c = 1 + (nl.offsets[i + 1] - nl.offsets[i]);
      for (auto k = nl.offsets[i]; k < nl.offsets[i + 1]; ++k) c += kContact * nl.live[static_cast<std::size_t>(k)];
      cost[i + 1] = cost[i] + c;
    }
    const double total = static_cast<double>(cost[n]);
    std::size_t row = 0;
    for (int t = 1; t < threads; ++t) {
      const double target = total * t / threads;
      while (row < n && static_cast<double>(cost[row]) < target) ++row;
      nl.thread_rows[t] = row;
    }
  }
  nl.set_thread_extents();
  sc.spare = std::move(old);
}

void NeighborList::set_live() {
  live.resize(history.size());
  for (std::size_t k = 0; k < history.size(); ++k) live[k] = history[k].nonzero() ? 1 : 0;
}

void NeighborList::set_thread_extents() {
  const std::size_t threads = thread_rows.empty() ? 0 : thread_rows.size() - 1;
  thread_hi.assign(threads, 0);
  for (std::size_t t = 0; t < threads; ++t) {
    std::size_t hi = thread_rows[t + 1];
    for (std::size_t i = thread_rows[t]; i < thread_rows[t + 1]; ++i)
      for (auto k = offsets[i]; k < offsets[i + 1]; ++k)
        hi = std::max(hi, static_cast<std::size_t>(neighbors[static_cast<std::size_t>(k)]) + 1);
    thread_hi[t] = hi;
  }
}

}  // namespace dd
