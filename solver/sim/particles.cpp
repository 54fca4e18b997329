#include "solver/sim/particles.hpp"

#include <utility>

namespace dd {

void Particles::resize_like(Particles& q, std::size_t n) {
  // resize keeps the storage of the last call: no allocation, and only new elements are initialised
  q.id.resize(n);
  q.x.resize(n);
  q.v.resize(n);
  q.w.resize(n);
  q.f.resize(n);
  q.t.resize(n);
  q.radius.resize(n);
  q.mass.resize(n);
  q.inv_mass.resize(n);
  q.inv_inertia.resize(n);
  q.wall_contacts.resize(n);
}

void Particles::permute_copy_team(const std::int32_t* perm, std::size_t n, Particles& q) const {
#pragma omp for schedule(static) nowait
  for (std::size_t k = 0; k < n; ++k) {
    const auto i = static_cast<std::size_t>(perm[k]);
    q.id[k] = id[i];
    q.x[k] = x[i];
    q.v[k] = v[i];
    q.w[k] = w[i];
    q.f[k] = f[i];
    q.t[k] = t[i];
    q.radius[k] = radius[i];
    q.mass[k] = mass[i];
    q.inv_mass[k] = inv_mass[i];
    q.inv_inertia[k] = inv_inertia[i];
    q.wall_contacts[k] = wall_contacts[i];
  }
}

}  // namespace dd
