#include "solver/contact/contact_batch.hpp"

#include "solver/contact/contact_law.hpp"

#include <atomic>
#include <cmath>
#include <stdexcept>
#include <string>

namespace dd::contact {
namespace {

/// One lane of the batch: its geometry, then contact_kernel (contact_law.hpp), the scalar law's own source.
/// `Rolling`: EPSD2 (else none), its spring storing the rotation or, with `TorqueMemory`, the projected torque
/// (contact.rolling_history); `Cohesion` a model of cohesion_registry.hpp with kBatch. A function of its own so
/// that its locals (structs passed by reference) are plain locals once inlined: declared in the `omp simd` loop,
/// they would become per-lane arrays in memory and the loop would no longer vectorise.
template <bool Rolling, class Cohesion, bool reduce, bool Wall, bool TorqueMemory>
__attribute__((always_inline)) inline void batch_lane(const PairConstants& pc, ContactBatch& b, std::size_t l,
                                                      double dt) {
  constexpr RollingModel kRolling = Rolling ? RollingModel::kEpsd2 : RollingModel::kNone;
  PairConstants lc;
  lc.e_star = Wall ? b.e_star[l] : pc.e_star;
  lc.g_star = Wall ? b.g_star[l] : pc.g_star;
  lc.beta = Wall ? b.beta[l] : pc.beta;
  lc.ced_j_m3 = Wall ? b.ced[l] : pc.ced_j_m3;
  lc.friction = Wall ? b.mu[l] : pc.friction;
  lc.rolling_friction = Wall ? b.mu_r[l] : pc.rolling_friction;
  lc.rolling_cohesion_weight = Wall ? b.w_coh[l] : pc.rolling_cohesion_weight;
  lc.rolling_history = TorqueMemory ? RollingHistory::kTorqueProjected : RollingHistory::kRotation;
  LaneContact g;
  const double ri = b.ri[l];
  const L3 d{b.dx[l], b.dy[l], b.dz[l]};
  const double dist = std::sqrt(b.dist2[l]);
  g.n = unit_normal(d, dist);
  double ov;
  if constexpr (!Wall) {
    // TimeStep::pair_forces_scalar (sim/time_step.cpp): pair geometry
    const double rj = b.rj[l];
    g.delta = ri + rj - dist;
    g.r_eff = effective_radius(ri, rj);
    g.m_eff = effective_mass(b.mi[l], b.mj[l]);
    g.lever_i = ri - 0.5 * g.delta;
    g.lever_j = rj - 0.5 * g.delta;
    g.cohesion_area = Cohesion::pair_area(dist, ri, rj, g.delta, g.r_eff);
    g.w_j = L3{b.wjx[l], b.wjy[l], b.wjz[l]};
    ov = g.delta / (rj < ri ? rj : ri);
  } else {
    // wall_forces_impl: d = x_i - closest point, R* = r, m* = m, lever_i = |d|, lever_j = 0, w_j = 0
    g.delta = ri - dist;
    g.r_eff = ri;
    g.m_eff = b.mi[l];
    g.lever_i = dist;
    g.lever_j = 0.0;
    g.cohesion_area = Cohesion::Wall::wall_area(dist, ri);
    g.w_j = L3{0.0, 0.0, 0.0};
    ov = g.delta / ri;
  }
  g.rolling_inertia = 0.0;
  g.v_rel = L3{b.vx[l], b.vy[l], b.vz[l]};
  g.w_i = L3{b.wix[l], b.wiy[l], b.wiz[l]};
  LaneHistory h{{b.sx[l], b.sy[l], b.sz[l]}, {b.rx[l], b.ry[l], b.rz[l]}, 0.0};
  const LaneResult r = contact_kernel<kRolling, Cohesion>(lc, g, h, dt, reduce);
  b.sx[l] = h.shear.x;
  b.sy[l] = h.shear.y;
  b.sz[l] = h.shear.z;
  if constexpr (Rolling) {
    b.rx[l] = h.rolling.x;
    b.ry[l] = h.rolling.y;
    b.rz[l] = h.rolling.z;
  }
  b.fx[l] = r.force_i.x;
  b.fy[l] = r.force_i.y;
  b.fz[l] = r.force_i.z;
  b.tix[l] = r.torque_i.x;
  b.tiy[l] = r.torque_i.y;
  b.tiz[l] = r.torque_i.z;
  b.tjx[l] = r.torque_j.x;
  b.tjy[l] = r.torque_j.y;
  b.tjz[l] = r.torque_j.z;
  b.ov[l] = ov;
}

/// The lane loop over lanes [0, count).
template <bool Rolling, class Cohesion, bool reduce, bool Wall, bool TorqueMemory>
__attribute__((always_inline)) inline void batch_body(const PairConstants& pc, ContactBatch& b, std::size_t count,
                                                      double dt) {
#pragma omp simd
  for (std::size_t l = 0; l < count; ++l) batch_lane<Rolling, Cohesion, reduce, Wall, TorqueMemory>(pc, b, l, dt);
}

// SSE2, AVX2 and AVX-512 copies of the kernel, the widest the CPU has chosen at run time. None contracts a multiply
// and an add (-ffp-contract=off for this file; AVX2 is compiled without FMA anyway), so all round alike. AVX-512
// (8 lanes) took 6-15 % less time per step than AVX2 on settled 3k and 10k beds, 1 thread (bench/bench_isa.cpp).
using BatchFn = void (*)(const PairConstants&, ContactBatch&, std::size_t, double, bool);
template <bool Roll, class Coh, bool Wall, bool Torque>
void batch_sse2(const PairConstants& pc, ContactBatch& b, std::size_t count, double dt, bool reduce) {
  if (reduce) batch_body<Roll, Coh, true, Wall, Torque>(pc, b, count, dt);
  else batch_body<Roll, Coh, false, Wall, Torque>(pc, b, count, dt);
}
template <bool Roll, class Coh, bool Wall, bool Torque>
__attribute__((target("avx2"))) void batch_avx2(const PairConstants& pc, ContactBatch& b, std::size_t count, double dt,
                                                bool reduce) {
  if (reduce) batch_body<Roll, Coh, true, Wall, Torque>(pc, b, count, dt);
  else batch_body<Roll, Coh, false, Wall, Torque>(pc, b, count, dt);
}
template <bool Roll, class Coh, bool Wall, bool Torque>
__attribute__((target("avx512f"))) void batch_avx512(const PairConstants& pc, ContactBatch& b, std::size_t count,
                                                     double dt, bool reduce) {
  if (reduce) batch_body<Roll, Coh, true, Wall, Torque>(pc, b, count, dt);
  else batch_body<Roll, Coh, false, Wall, Torque>(pc, b, count, dt);
}
template <bool Roll, class Coh, bool Wall, bool Torque = false>
BatchFn pick(BatchIsa isa) {
  switch (isa) {
    case BatchIsa::kAvx512: return &batch_avx512<Roll, Coh, Wall, Torque>;
    case BatchIsa::kAvx2: return &batch_avx2<Roll, Coh, Wall, Torque>;
    default: return &batch_sse2<Roll, Coh, Wall, Torque>;
  }
}

/// [wall][rolling none, EPSD2 rotation memory, EPSD2 torque memory][cohesion model, registry order; nullptr where the
/// model has no batch form] for one instruction set.
template <class... M>
struct KernelTableOf {
  static constexpr std::size_t kModels = sizeof...(M);
  BatchFn fn[2][3][kModels];
  template <bool Wall>
  void fill(BatchIsa isa, BatchFn (&row)[3][kModels]) {
    const BatchFn none[kModels] = {pick_if<false, M, Wall, false>(isa)...};
    const BatchFn rot[kModels] = {pick_if<true, M, Wall, false>(isa)...};
    const BatchFn torque[kModels] = {pick_if<true, M, Wall, true>(isa)...};
    for (std::size_t c = 0; c < kModels; ++c) {
      row[0][c] = none[c];
      row[1][c] = rot[c];
      row[2][c] = torque[c];
    }
  }
  explicit KernelTableOf(BatchIsa isa) {
    fill<false>(isa, fn[0]);
    fill<true>(isa, fn[1]);
  }
  template <bool Roll, class Coh, bool Wall, bool Torque>
  static BatchFn pick_if(BatchIsa isa) {
    if constexpr (Coh::kBatch) return pick<Roll, Coh, Wall, Torque>(isa);
    else return nullptr;
  }
  /// The model's position in the registry (kModels if outside it).
  static std::size_t index(CohesionModel c) {
    const auto i = static_cast<std::size_t>(c);
    return i < kModels ? i : kModels;
  }
};
template <class... M>
KernelTableOf<M...> kernel_table(BatchIsa isa, ModelList<CohesionModel, M...>) {
  return KernelTableOf<M...>(isa);
}
using KernelTable = decltype(kernel_table(BatchIsa::kSse2, CohesionModels{}));

BatchIsa widest_supported() {
  if (__builtin_cpu_supports("avx512f")) return BatchIsa::kAvx512;
  if (__builtin_cpu_supports("avx2")) return BatchIsa::kAvx2;
  return BatchIsa::kSse2;
}

std::atomic<int> forced_isa{-1};  // -1: the automatic choice

}  // namespace

const char* to_string(BatchIsa isa) {
  switch (isa) {
    case BatchIsa::kAvx512: return "avx512";
    case BatchIsa::kAvx2: return "avx2";
    default: return "sse2";
  }
}

bool batch_isa_supported(BatchIsa isa) {
  switch (isa) {
    case BatchIsa::kAvx512: return __builtin_cpu_supports("avx512f");
    case BatchIsa::kAvx2: return __builtin_cpu_supports("avx2");
    default: return true;
  }
}

BatchIsa batch_isa() {
  static const BatchIsa automatic = widest_supported();
  const int f = forced_isa.load(std::memory_order_relaxed);
  return f < 0 ? automatic : static_cast<BatchIsa>(f);
}

void force_batch_isa(std::optional<BatchIsa> isa) {
  if (isa && !batch_isa_supported(*isa))
    throw std::invalid_argument(std::string("this CPU does not support the ") + to_string(*isa) + " batch kernel");
  forced_isa.store(isa ? static_cast<int>(*isa) : -1, std::memory_order_relaxed);
}

void evaluate_contact_batch(RollingModel r, CohesionModel c, const PairConstants& pc, ContactBatch& b,
                            std::size_t count, double dt, bool reduce, bool wall) {
  static const KernelTable tables[3] = {KernelTable(BatchIsa::kSse2), KernelTable(BatchIsa::kAvx2),
                                        KernelTable(BatchIsa::kAvx512)};
  const std::size_t ci = KernelTable::index(c);
  const int ri = r != RollingModel::kEpsd2 ? 0 : (pc.rolling_history == RollingHistory::kTorqueProjected ? 2 : 1);
  const BatchFn fn = ci < KernelTable::kModels ? tables[static_cast<int>(batch_isa())].fn[wall ? 1 : 0][ri][ci] : nullptr;
  if (!fn) throw std::logic_error(std::string("the batch kernel has no form of cohesion model ") + to_string(c));
  fn(pc, b, count, dt, reduce);
}

}  // namespace dd::contact
