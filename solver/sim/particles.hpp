#pragma once
/// Particle state as structure of arrays; the order changes at every neighbour-list rebuild (cell sort),
/// the id does not.
#include <array>
#include <cstdint>
#include <vector>

#include "solver/contact/contact_law.hpp"
#include "solver/core/vec.hpp"

namespace dd {

/// Memory of one particle-wall contact.
struct WallContactSlot {
  int wall = -1;  ///< -1: free
  contact::ContactHistory history;
};
constexpr int kWallSlots = 4;  ///< a sphere touches at most 3 faces of a box corner at once
using WallSlots = std::array<WallContactSlot, kWallSlots>;

struct Particles {
  std::vector<std::int64_t> id;
  std::vector<Vec3> x;       ///< position, m
  std::vector<Vec3> v;       ///< velocity, m/s
  std::vector<Vec3> w;       ///< angular velocity, rad/s
  std::vector<Vec3> f;       ///< force, N
  std::vector<Vec3> t;       ///< torque, N m
  std::vector<double> radius, mass, inv_mass, inv_inertia;
  std::vector<WallSlots> wall_contacts;

  std::size_t size() const { return id.size(); }

  /// Adds a solid sphere of the given density (moment of inertia 2/5 m r^2).
  void add(std::int64_t pid, const Vec3& pos, double r, double density_kg_m3, const Vec3& vel = Vec3::Zero(),
           const Vec3& omega = Vec3::Zero()) {
    const double m = density_kg_m3 * 4.0 / 3.0 * M_PI * r * r * r;
    id.push_back(pid);
    x.push_back(pos);
    v.push_back(vel);
    w.push_back(omega);
    f.push_back(Vec3::Zero());
    t.push_back(Vec3::Zero());
    radius.push_back(r);
    mass.push_back(m);
    inv_mass.push_back(1.0 / m);
    inv_inertia.push_back(1.0 / (0.4 * m * r * r));
    wall_contacts.push_back(WallSlots{});
  }

  /// The reordering copy scratch[k] = this[perm[k]] (the neighbour-list rebuild's cell sort) as an orphaned `omp for`:
  /// each thread of the calling team copies its share, with no barrier at the end. `scratch` must already have
  /// size n (resize_like()); swapping it in afterwards leaves it holding the old order, its storage reused next time.
  void permute_copy_team(const std::int32_t* perm, std::size_t n, Particles& scratch) const;
  /// Sizes every array of `q` to n (keeping its storage).
  static void resize_like(Particles& q, std::size_t n);
};

}  // namespace dd
