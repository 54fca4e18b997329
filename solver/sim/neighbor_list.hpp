#pragma once
/// Half neighbour list in CSR form with the contact history stored beside each entry.
#include <cstdint>
#include <vector>

#include "solver/contact/contact_law.hpp"
#include "solver/geometry/wall.hpp"
#include "solver/sim/particles.hpp"

namespace dd {

/// Uniform cells over the domain box, edge >= the largest interaction distance.
struct CellGrid {
  Vec3 lo = Vec3::Zero();
  double cell_m = 1.0;
  int nx = 1, ny = 1, nz = 1;
  void init(const DomainBox& box, double cell_size_m);
  std::int64_t cell_count() const { return static_cast<std::int64_t>(nx) * ny * nz; }
  /// Cell of a position inside the box (callers check the box first).
  std::int32_t cell_of(const Vec3& p) const;
};

struct NeighborList {
  std::vector<std::int64_t> offsets;            ///< row i: [offsets[i], offsets[i+1])
  std::vector<std::int32_t> neighbors;          ///< partner index j > i
  std::vector<contact::ContactHistory> history; ///< one per entry
  /// The cohesion model's state per entry (cohesion_model.hpp kState: the capillary bridge flag, ...); empty when
  /// no chosen model keeps one, so the base model's history stays as small as it was.
  std::vector<double> state;
  /// Per entry: 0 means the history is all zero, so the batched pair loop skips reading it for a separated pair
  /// (48 bytes per entry otherwise streamed every step). Kept up to date by that loop only; not saved in
  /// checkpoints (set_live() recomputes it).
  std::vector<unsigned char> live;
  std::vector<std::size_t> thread_rows;         ///< row ranges of equal work per thread (size threads+1)
  /// Per thread: one past the highest particle index its rows touch (row or partner); not saved in checkpoints
  /// (set_thread_extents() recomputes it).
  std::vector<std::size_t> thread_hi;
  void set_thread_extents();
  void set_live();
};

/// Storage kept from one rebuild to the next (the list before the last one, the per-thread parts), so that a
/// rebuild reuses memory instead of allocating, zeroing and page-faulting it afresh.
struct NeighborScratch {
  NeighborList spare;
  Particles particles;  ///< the particles' previous order (the target of Particles::permute_copy_team)
  std::vector<std::vector<std::int32_t>> part_nb;
  std::vector<std::vector<contact::ContactHistory>> part_h;
  std::vector<std::vector<double>> part_b;
  std::vector<std::vector<unsigned char>> part_l;
  /// The cell sort's arrays: cell per particle (old order), the permutation, cell per particle (new order), the
  /// first entry of each cell, the per-thread counts (threads x cells) and the per-row cost of the thread split.
  std::vector<std::int32_t> cell, perm, sorted_cell, start, counts;
  std::vector<std::int64_t> cost;
  std::vector<std::int32_t> row_ext;  ///< per row: one past its highest partner (0: no partner)
};

/// Sorts the particles by cell, builds the list for cutoff r_i + r_j + skin_m (the Verlet skin, or the
/// capillary rupture distance where that is larger: Simulation's pair reach), and carries the history of
/// the old list over by particle identity. Throws PhysicsError if a particle is outside the domain.
/// Cells of edge >= `cell_size_m` (the largest interaction distance) are laid over the particles' bounding box.
/// `model_state`: also keep (and carry over) the cohesion model's per-entry state (NeighborList::state). `drop_apart_history`: carry over only the
/// history of pairs that touch now (LIGGGHTS 3.8's rebuild; needed where springs outlive the contact).
/// Splits rows [0, n) into `parts` ranges of about equal cost (rows[0] = 0, rows[parts] = n): range u ends at the
/// first row whose cost prefix reaches total u / parts. `cost[i + 1]` is the cost prefix of row i within its block
/// (blocks of rows [n u / blocks, n (u + 1) / blocks)); `block_sum[u]` is block u's total.
void split_rows_by_cost(const std::int64_t* cost, const std::int64_t* block_sum, std::size_t n, std::size_t blocks,
                        int parts, std::vector<std::size_t>& rows);

void rebuild_neighbor_list(Particles& p, NeighborList& list, double cell_size_m, const DomainBox& domain,
                           double skin_m, int threads, bool model_state = false, NeighborScratch* scratch = nullptr,
                           bool drop_apart_history = false);

}  // namespace dd
