#include "solver/sim/neighbor_list.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <omp.h>

#include "solver/core/errors.hpp"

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

/// Model state of pair (a, b) in the old list (old indices); 0 if absent. The state has no orientation.
double find_old_state(const NeighborList& old, std::int32_t a, std::int32_t b) {
  if (old.state.size() != old.neighbors.size()) return 0.0;
  for (auto k = old.offsets[a]; k < old.offsets[a + 1]; ++k)
    if (old.neighbors[k] == b) return old.state[k];
  for (auto k = old.offsets[b]; k < old.offsets[b + 1]; ++k)
    if (old.neighbors[k] == a) return old.state[k];
  return 0.0;
}

[[noreturn]] void lost_particle(const Particles& p, std::size_t i, const DomainBox& d) {
  std::ostringstream os;
  os << "particle " << p.id[i] << " left the domain (position " << p.x[i].transpose() << " m, velocity "
     << p.v[i].transpose() << " m/s; domain " << d.lo.transpose() << " to " << d.hi.transpose()
     << " m): the run is unstable or a wall leaks";
  throw PhysicsError(os.str());
}

}  // namespace

void split_rows_by_cost(const std::int64_t* cost, const std::int64_t* block_sum, std::size_t n, std::size_t blocks,
                        int parts, std::vector<std::size_t>& rows) {
  rows.assign(static_cast<std::size_t>(std::max(1, parts)) + 1, n);
  rows[0] = 0;
  std::vector<std::int64_t> base(blocks + 1, 0);
  for (std::size_t u = 0; u < blocks; ++u) base[u + 1] = base[u] + block_sum[u];
  const double total = static_cast<double>(base[blocks]);
  auto global_cost = [&](std::size_t row) -> std::int64_t {
    if (row == 0) return 0;
    std::size_t u = 0;
    while (n * (u + 1) / blocks < row) ++u;  // the block whose prefix holds entry `row`
    return base[u] + cost[row];
  };
  // As a serial pass over the global prefix: the first row at or after the previous one with cost >= target, or n.
  std::size_t row = 0;
  for (int u = 1; u < parts; ++u) {
    const double target = total * u / parts;
    std::size_t a = row, b = n;
    while (a < b) {
      const std::size_t mid = a + (b - a) / 2;
      if (static_cast<double>(global_cost(mid)) < target) a = mid + 1;
      else b = mid;
    }
    row = a;
    rows[static_cast<std::size_t>(u)] = row;
  }
}

void rebuild_neighbor_list(Particles& p, NeighborList& list, double cell_size_m, const DomainBox& domain,
                           double skin_m, int threads, bool model_state, NeighborScratch* scratch,
                           bool drop_apart_history) {
  const std::size_t n = p.size();
  const int nt = std::max(1, threads);
  NeighborScratch local;
  NeighborScratch& sc = scratch ? *scratch : local;
  const Particles& q = sc.particles;  // the new order, once sorted (swapped into p at the end)
  // Everything in one parallel region; each step below gives the same arrays as the serial pass it replaces
  // (bounds as a min/max reduction, the counting sort with per-thread counts of contiguous particle blocks, which
  // keeps it stable, i.e. the same permutation), so the list and the particle order do not depend on the threads.
  const Vec3 big = Vec3::Constant(1e300);
  std::vector<Vec3> t_lo(static_cast<std::size_t>(nt), big), t_hi(static_cast<std::size_t>(nt), -big);
  std::vector<std::size_t> t_lost(static_cast<std::size_t>(nt), n);
  std::vector<std::int64_t> t_sum(static_cast<std::size_t>(nt), 0);
  std::size_t lost = n;
  CellGrid grid;
  std::size_t ncell = 0;
  NeighborList old;
  NeighborList& nl = list;
  bool has_old = false;
  if (!model_state) sc.spare.state.clear();
  auto& cell = sc.cell;
  auto& perm = sc.perm;
  auto& sorted_cell = sc.sorted_cell;
  auto& start = sc.start;
  auto& counts = sc.counts;
  auto& part_nb = sc.part_nb;
  auto& part_h = sc.part_h;
  auto& part_b = sc.part_b;
  auto& part_l = sc.part_l;
  part_nb.resize(static_cast<std::size_t>(nt));
  part_h.resize(static_cast<std::size_t>(nt));
  part_b.resize(static_cast<std::size_t>(nt));
  part_l.resize(static_cast<std::size_t>(nt));
  std::vector<std::int64_t> part_base(static_cast<std::size_t>(nt), 0);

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
            const double cut = q.radius[i] + q.radius[j] + skin_m;
            if ((q.x[i] - q.x[j]).squaredNorm() < cut * cut) visit(j);
          }
        }
      }
    }
  };

  // Sized before the region (they depend on n only); the old list is restored if a particle is lost.
  cell.resize(n);
  perm.resize(n);
  sorted_cell.resize(n);
  Particles::resize_like(sc.particles, n);
  old = std::move(list);
  nl = std::move(sc.spare);  // only its storage: every entry is written below
  nl.offsets.resize(n + 1);
  nl.offsets[0] = 0;
  has_old = old.offsets.size() == n + 1;
  if (threads > 1) sc.cost.resize(n + 1);
  sc.row_ext.resize(n);

#pragma omp parallel num_threads(nt)
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const auto team = static_cast<std::size_t>(omp_get_num_threads());
    const std::size_t lo = n * t / team, hi = n * (t + 1) / team;
    // Bounds of this block; the first particle outside the domain (also catches NaN).
    {
      Vec3 blo = big, bhi = -big;
      std::size_t first_lost = n;
      for (std::size_t i = lo; i < hi; ++i) {
        if (!domain.contains(p.x[i])) {
          first_lost = i;
          break;
        }
        blo = blo.cwiseMin(p.x[i]);
        bhi = bhi.cwiseMax(p.x[i]);
      }
      t_lo[t] = blo;
      t_hi[t] = bhi;
      t_lost[t] = first_lost;
    }
#pragma omp barrier
#pragma omp single
    {
      for (std::size_t u = 0; u < team; ++u) lost = std::min(lost, t_lost[u]);
      if (lost == n) {
        // Cells cover only the particles' bounding box, so a large, mostly empty domain costs nothing.
        DomainBox bounds{big, -big};
        for (std::size_t u = 0; u < team; ++u) {
          bounds.lo = bounds.lo.cwiseMin(t_lo[u]);
          bounds.hi = bounds.hi.cwiseMax(t_hi[u]);
        }
        if (n == 0) bounds = domain;
        bounds.hi += Vec3::Constant(1e-9 + 1e-9 * cell_size_m);
        grid.init(bounds, cell_size_m);
        ncell = static_cast<std::size_t>(grid.cell_count());
        start.resize(ncell + 1);
        counts.resize(team * ncell);
      }
    }
    if (lost == n) {
      // Counting sort by cell (neighbours in space become neighbours in memory): counts per block ...
      std::int32_t* cnt = counts.data() + t * ncell;
      std::fill(cnt, cnt + ncell, 0);
      for (std::size_t i = lo; i < hi; ++i) {
        const std::int32_t c = grid.cell_of(p.x[i]);
        cell[i] = c;
        ++cnt[c];
      }
#pragma omp barrier
      // ... the prefix sum over cells, giving each block its first slot in each cell (one thread: it is short, and a
      // parallel one costs two more synchronisations) ...
#pragma omp single
      {
        std::int32_t off = 0;
        for (std::size_t c = 0; c < ncell; ++c) {
          start[c] = off;
          for (std::size_t u = 0; u < team; ++u) {
            const std::int32_t k = counts[u * ncell + c];
            counts[u * ncell + c] = off;
            off += k;
          }
        }
        start[ncell] = off;
      }
      // ... and the scatter, each block in particle order (stable).
      for (std::size_t i = lo; i < hi; ++i) perm[static_cast<std::size_t>(cnt[cell[i]]++)] = static_cast<std::int32_t>(i);
#pragma omp barrier
      // The particles in the new order go to sc.particles (swapped in after the region), read from there below.
      p.permute_copy_team(perm.data(), n, sc.particles);
#pragma omp for schedule(static)
      for (std::size_t k = 0; k < n; ++k) sorted_cell[k] = cell[static_cast<std::size_t>(perm[k])];
      // One pass: each thread lists its contiguous block of rows into private arrays (with the carried-over
      // history), which are then concatenated in row order (the same list as counting first and filling second).
      // The same pass sums the rows' costs for the thread split (below) and notes each row's highest partner.
      // Filled as locals (their storage taken from the scratch and handed back before the barrier): the vector
      // headers of part_*[0] and part_*[1] share a cache line, and each push_back stores its end pointer, so
      // filling them in place made the two cores fight over that line (the rebuild took as long on 2 threads as on
      // 1 in medium10k's speed case).
      std::vector<std::int32_t> nb = std::move(part_nb[t]);
      std::vector<contact::ContactHistory> hs = std::move(part_h[t]);
      std::vector<double> bs = std::move(part_b[t]);
      std::vector<unsigned char> ls = std::move(part_l[t]);
      nb.clear();
      hs.clear();
      bs.clear();
      ls.clear();
      // The old list's density of entries per row is a good guess (saves the regrowth copies).
      const std::size_t guess = n > 0 ? old.neighbors.size() * (hi - lo) / n * 9 / 8 + 16 : 0;
      nb.reserve(guess);
      hs.reserve(guess);
      ls.reserve(guess);
      if (model_state) bs.reserve(guess);
      struct Apart {
        std::int32_t j;
        double state;
        contact::ContactHistory h;  // zero, but kept as found (a flipped zero is -0)
      };
      std::vector<Apart> apart;  // one row's separated entries while its touching ones move to the front
      // Rows split so that each thread gets about the same work: particles, entries, and the entries with history
      // (pairs in contact, which the kernel evaluates) weighted kContact more. The cost prefix is summed per block
      // (cost[i + 1] over the block's rows up to i); the search below adds the blocks before (integers: the same
      // sums as a serial pass).
      constexpr std::int64_t kContact = 3;
      std::int64_t* cost = sc.cost.data();
      std::int32_t* row_ext = sc.row_ext.data();
      std::int64_t run = 0;
      for (std::size_t i = lo; i < hi; ++i) {
        const std::size_t first = nb.size();
        std::int64_t live = 0;
        std::int32_t ext = 0;
        for_neighbors(i, [&](std::int32_t j) {
          nb.push_back(j);
          hs.push_back(has_old ? find_old(old, perm[i], perm[j]) : contact::ContactHistory{});
          // A spring kept past separation (SimulationSetup::shear_memory_until_rebuild) ends here unless the pair
          // touches again, as LIGGGHTS copies only touching pairs' history at its rebuild.
          if (drop_apart_history && hs.back().nonzero()) {
            const double rs = q.radius[i] + q.radius[j];
            if ((q.x[i] - q.x[j]).squaredNorm() >= rs * rs) hs.back() = contact::ContactHistory{};
          }
          const unsigned char l = hs.back().nonzero() ? 1 : 0;
          ls.push_back(l);
          live += l;
          ext = std::max(ext, j + 1);
          if (model_state) bs.push_back(has_old ? find_old_state(old, perm[i], perm[j]) : 0.0);
        });
        // The row's touching entries (those with history) first, each group in cell order: the pair walk's
        // touch test then mostly takes the same way several entries in a row, and its branch is predicted better
        // than with the two kinds mixed (medium10k's speed case at 1 thread: faster in 13 of 13 interleaved runs,
        // median loop 14.3 s against 16.0 s; bench/results/liggghts-side-by-side-history.md, 2026-12-14 04:49).
        if (live > 0 && live < static_cast<std::int64_t>(nb.size() - first)) {
          std::size_t w = first;
          apart.clear();
          for (std::size_t k = first; k < nb.size(); ++k) {
            if (ls[k]) {
              nb[w] = nb[k];
              hs[w] = hs[k];
              if (model_state) bs[w] = bs[k];
              ls[w++] = 1;
            } else {
              apart.push_back({nb[k], model_state ? bs[k] : 0.0, hs[k]});
            }
          }
          for (const auto& e : apart) {
            nb[w] = e.j;
            hs[w] = e.h;
            if (model_state) bs[w] = e.state;
            ls[w++] = 0;
          }
        }
        nl.offsets[i + 1] = static_cast<std::int64_t>(nb.size());  // within the block; made global below
        run += 1 + static_cast<std::int64_t>(nb.size() - first) + kContact * live;
        if (threads > 1) cost[i + 1] = run;
        row_ext[i] = ext;
      }
      t_sum[t] = run;
      part_nb[t] = std::move(nb);
      part_h[t] = std::move(hs);
      part_b[t] = std::move(bs);
      part_l[t] = std::move(ls);
#pragma omp barrier
#pragma omp single
      {
        std::int64_t entries = 0;
        for (std::size_t u = 0; u < team; ++u) {
          part_base[u] = entries;
          entries += static_cast<std::int64_t>(part_nb[u].size());
        }
        const auto e = static_cast<std::size_t>(entries);
        nl.neighbors.resize(e);
        nl.history.resize(e);
        nl.live.resize(e);
        if (model_state) nl.state.resize(e);
        nl.thread_rows.assign(static_cast<std::size_t>(nt) + 1, n);
        nl.thread_rows[0] = 0;
        if (threads > 1) split_rows_by_cost(cost, t_sum.data(), n, team, threads, nl.thread_rows);
        // One past the highest index each thread's rows touch (NeighborList::set_thread_extents).
        nl.thread_hi.assign(static_cast<std::size_t>(nt), 0);
        for (std::size_t u = 0; u < static_cast<std::size_t>(nt); ++u) {
          std::size_t ext = nl.thread_rows[u + 1];
          for (std::size_t i = nl.thread_rows[u]; i < nl.thread_rows[u + 1]; ++i)
            ext = std::max(ext, static_cast<std::size_t>(row_ext[i]));
          nl.thread_hi[u] = ext;
        }
      }  // the concatenation, each thread its block
      const std::int64_t base = part_base[t];
      for (std::size_t i = lo; i < hi; ++i) nl.offsets[i + 1] += base;
      std::copy(part_nb[t].begin(), part_nb[t].end(), nl.neighbors.begin() + base);
      std::copy(part_h[t].begin(), part_h[t].end(), nl.history.begin() + base);
      std::copy(part_l[t].begin(), part_l[t].end(), nl.live.begin() + base);
      if (model_state) std::copy(part_b[t].begin(), part_b[t].end(), nl.state.begin() + base);
    }
  }
  if (lost < n) {
    sc.spare = std::move(nl);
    nl = std::move(old);
    lost_particle(p, lost, domain);
  }
  std::swap(p, sc.particles);  // sc.particles keeps the old order (and its storage for next time)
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
