#include "sim/particles.hpp"

namespace dd {
namespace {

template <class T>
void apply(std::vector<T>& a, const std::vector<std::int32_t>& perm) {
  std::vector<T> out(a.size());
  for (std::size_t k = 0; k < perm.size(); ++k) out[k] = a[static_cast<std::size_t>(perm[k])];
  a.swap(out);
}

}  // namespace

void Particles::permute(const std::vector<std::int32_t>& perm) {
  apply(id, perm);
  apply(x, perm);
  apply(v, perm);
  apply(w, perm);
  apply(f, perm);
  apply(t, perm);
  apply(radius, perm);
  apply(mass, perm);
  apply(inv_mass, perm);
  apply(inv_inertia, perm);
  apply(wall_contacts, perm);
}

}  // namespace dd
