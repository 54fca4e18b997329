#include "contact/contact_batch.hpp"

#include <atomic>
#include <cmath>
#include <stdexcept>
#include <string>

namespace dd::contact {
namespace {

/// One lane loop; `Rolling`: EPSD2 (else none), its spring storing the rotation or, with `TorqueMemory`, the
/// projected torque (contact.rolling_history). The comments name the scalar code (contact_law.hpp and the headers
/// it includes) that each group of lines reproduces operation by operation.
template <bool Rolling, CohesionModel Cohesion, bool reduce, bool Wall, bool TorqueMemory>
__attribute__((always_inline)) inline void batch_body(const PairConstants& pc, ContactBatch& b, std::size_t count,
                                                      double dt) {
  const double c_damp = -2.0 * std::sqrt(5.0 / 6.0);
#pragma omp simd
  for (std::size_t l = 0; l < count; ++l) {
    // The contact family's constants: one set for particle pairs, per lane for walls (wall materials differ).
    const double e_star = Wall ? b.e_star[l] : pc.e_star, g_star = Wall ? b.g_star[l] : pc.g_star;
    const double beta = Wall ? b.beta[l] : pc.beta, ced = Wall ? b.ced[l] : pc.ced_j_m3;
    const double mu = Wall ? b.mu[l] : pc.friction, mu_r = Wall ? b.mu_r[l] : pc.rolling_friction;
    const double w_coh = Wall ? b.w_coh[l] : pc.rolling_cohesion_weight;
    double dist, nx, ny, nz, delta, r_eff, m_eff, lever_i, lever_j, area = 0.0, ov;
    double wjx = 0.0, wjy = 0.0, wjz = 0.0;
    const double ri = b.ri[l];
    if constexpr (!Wall) {
      // compute_forces_impl: pair geometry
      const double rj = b.rj[l];
      const double rsum = ri + rj;
      dist = std::sqrt(b.dist2[l]);
      const double inv_dist = 1.0 / dist;
      nx = b.dx[l] * inv_dist, ny = b.dy[l] * inv_dist, nz = b.dz[l] * inv_dist;
      delta = rsum - dist;
      r_eff = ri * rj / (ri + rj);
      m_eff = b.mi[l] * b.mj[l] / (b.mi[l] + b.mj[l]);
      lever_i = ri - 0.5 * delta;
      lever_j = rj - 0.5 * delta;
      if constexpr (Cohesion == CohesionModel::kSjkr) {
        const double a = (dist - ri - rj) * (dist + ri - rj) * (dist - ri + rj) * (dist + ri + rj);
        area = -M_PI / 4.0 * a / (dist * dist);
      } else if constexpr (Cohesion == CohesionModel::kSjkr2) {
        area = 2.0 * M_PI * delta * 2.0 * r_eff;
      }
      wjx = b.wjx[l], wjy = b.wjy[l], wjz = b.wjz[l];
      ov = delta / (rj < ri ? rj : ri);
    } else {
      // wall_forces_impl: d = x_i - closest point, R* = r, m* = m, lever_i = |d|, lever_j = 0, w_j = 0
      dist = std::sqrt(b.dist2[l]);
      const double inv_dist = 1.0 / dist;
      nx = b.dx[l] * inv_dist, ny = b.dy[l] * inv_dist, nz = b.dz[l] * inv_dist;
      delta = ri - dist;
      r_eff = ri;
      m_eff = b.mi[l];
      lever_i = dist;
      lever_j = 0.0;
      if constexpr (Cohesion == CohesionModel::kSjkr) area = M_PI * (ri * ri - dist * dist);
      else if constexpr (Cohesion == CohesionModel::kSjkr2) area = 2.0 * M_PI * (ri - dist) * 2.0 * ri;
      ov = delta / ri;
    }
    const double vx = b.vx[l], vy = b.vy[l], vz = b.vz[l];
    const double wix = b.wix[l], wiy = b.wiy[l], wiz = b.wiz[l];
    // hertz_stiffness, hertz_normal_force
    const double root = std::sqrt(r_eff * delta);
    const double s_n = 2.0 * e_star * root;
    const double k_n = 4.0 / 3.0 * e_star * root;
    const double gamma_n = c_damp * beta * std::sqrt(s_n * m_eff);
    const double v_n = (vx * nx + vy * ny) + vz * nz;
    const double f_hd = k_n * delta - gamma_n * v_n;
    double f_coh = 0.0;
    if constexpr (Cohesion != CohesionModel::kNone) f_coh = ced * area;
    const double f_normal = f_hd - f_coh;
    const double f_limit = std::fabs(reduce ? f_normal : f_hd);
    // v_c = v_rel - (lever_i w_i + lever_j w_j) x n, v_t = v_c - (v_c.n) n
    const double ax = lever_i * wix + lever_j * wjx;
    const double ay = lever_i * wiy + lever_j * wjy;
    const double az = lever_i * wiz + lever_j * wjz;
    const double vcx = vx - (ay * nz - az * ny);
    const double vcy = vy - (az * nx - ax * nz);
    const double vcz = vz - (ax * ny - ay * nx);
    const double vcn = (vcx * nx + vcy * ny) + vcz * nz;
    const double vtx = vcx - vcn * nx, vty = vcy - vcn * ny, vtz = vcz - vcn * nz;
    const double k_t = 8.0 * g_star * root;
    const double gamma_t = c_damp * beta * std::sqrt(k_t * m_eff);
    // tangential_history_force
    double sx = b.sx[l], sy = b.sy[l], sz = b.sz[l];
    const double sn = (sx * nx + sy * ny) + sz * nz;
    sx = sx - sn * nx;
    sy = sy - sn * ny;
    sz = sz - sn * nz;
    sx = sx + vtx * dt;
    sy = sy + vty * dt;
    sz = sz + vtz * dt;
    const double mk_t = -k_t;
    double fx = mk_t * sx, fy = mk_t * sy, fz = mk_t * sz;
    const double f_abs = std::sqrt((fx * fx + fy * fy) + fz * fz);
    const double limit = mu * f_limit;
    const bool slide = f_abs > limit;
    const double scale = limit / f_abs;
    const double cfx = fx * scale, cfy = fy * scale, cfz = fz * scale;
    // -cf/k_t with f = -k_t s, without the three divisions (the scalar law does the same)
    const double csx = sx * scale, csy = sy * scale, csz = sz * scale;
    sx = slide ? csx : sx;
    sy = slide ? csy : sy;
    sz = slide ? csz : sz;
    b.sx[l] = sx;
    b.sy[l] = sy;
    b.sz[l] = sz;
    const double dfx = fx - gamma_t * vtx, dfy = fy - gamma_t * vty, dfz = fz - gamma_t * vtz;
    fx = slide ? cfx : dfx;
    fy = slide ? cfy : dfy;
    fz = slide ? cfz : dfz;
    // force_i = f_normal n + f_t; torques -lever (n x f_t)
    b.fx[l] = f_normal * nx + fx;
    b.fy[l] = f_normal * ny + fy;
    b.fz[l] = f_normal * nz + fz;
    const double qx = ny * fz - nz * fy, qy = nz * fx - nx * fz, qz = nx * fy - ny * fx;
    const double mli = -lever_i, mlj = -lever_j;
    double tix = mli * qx, tiy = mli * qy, tiz = mli * qz;
    double tjx = mlj * qx, tjy = mlj * qy, tjz = mlj * qz;
    if constexpr (Rolling) {
      // EPSD2: limit mu_r R* (f_limit + w f_coh), k_r = k_t R*^2, no damping; rolling_spring_torque_from_rotation
      // or rolling_spring_torque
      double f_roll = f_limit;
      if constexpr (Cohesion != CohesionModel::kNone) f_roll += w_coh * f_coh;
      double wrx = wix - wjx, wry = wiy - wjy, wrz = wiz - wjz;
      const double wrn = (wrx * nx + wry * ny) + wrz * nz;
      wrx = wrx - wrn * nx;
      wry = wry - wrn * ny;
      wrz = wrz - wrn * nz;
      const double r_limit = mu_r * r_eff * f_roll;
      const double k_r = k_t * r_eff * r_eff;
      const double c_r = 0.0;
      double rx = b.rx[l], ry = b.ry[l], rz = b.rz[l];
      const double rn = (rx * nx + ry * ny) + rz * nz;
      rx = rx - rn * nx;
      ry = ry - rn * ny;
      rz = rz - rn * nz;
      double mrx, mry, mrz;
      if constexpr (TorqueMemory) {
        // rolling_spring_torque with project: the projected torque incremented by -k_r dt w_r, capped (and
        // stored capped) at the limit; the damping term with c_r = 0 as the scalar law forms it.
        const double kdt = k_r * dt;
        rx = rx - kdt * wrx;
        ry = ry - kdt * wry;
        rz = rz - kdt * wrz;
        const double m_abs = std::sqrt((rx * rx + ry * ry) + rz * rz);
        const bool roll_slide = m_abs > r_limit;
        const double rscale = r_limit / m_abs;
        const double crx = rx * rscale, cry = ry * rscale, crz = rz * rscale;
        b.rx[l] = roll_slide ? crx : rx;
        b.ry[l] = roll_slide ? cry : ry;
        b.rz[l] = roll_slide ? crz : rz;
        const double dmx = rx - c_r * wrx, dmy = ry - c_r * wry, dmz = rz - c_r * wrz;
        mrx = roll_slide ? crx : dmx;
        mry = roll_slide ? cry : dmy;
        mrz = roll_slide ? crz : dmz;
      } else {
        rx = rx + dt * wrx;
        ry = ry + dt * wry;
        rz = rz + dt * wrz;
        const double mk_r = -k_r;
        const double mx = mk_r * rx, my = mk_r * ry, mz = mk_r * rz;
        const double m_abs = std::sqrt((mx * mx + my * my) + mz * mz);
        const bool roll_slide = m_abs > r_limit;
        const double rscale = r_limit / m_abs;
        const double cmx = mx * rscale, cmy = my * rscale, cmz = mz * rscale;
        // -cm/k_r with m = -k_r r, as above
        const double crx = rx * rscale, cry = ry * rscale, crz = rz * rscale;
        b.rx[l] = roll_slide ? crx : rx;
        b.ry[l] = roll_slide ? cry : ry;
        b.rz[l] = roll_slide ? crz : rz;
        const double dmx = mx - c_r * wrx, dmy = my - c_r * wry, dmz = mz - c_r * wrz;
        mrx = roll_slide ? cmx : dmx;
        mry = roll_slide ? cmy : dmy;
        mrz = roll_slide ? cmz : dmz;
      }
      tix = tix + mrx;
      tiy = tiy + mry;
      tiz = tiz + mrz;
      tjx = tjx - mrx;
      tjy = tjy - mry;
      tjz = tjz - mrz;
    }
    b.tix[l] = tix;
    b.tiy[l] = tiy;
    b.tiz[l] = tiz;
    b.tjx[l] = tjx;
    b.tjy[l] = tjy;
    b.tjz[l] = tjz;
    b.ov[l] = ov;
  }
}

// SSE2, AVX2 and AVX-512 copies of the kernel, the widest the CPU has chosen at run time. None contracts a multiply
// and an add (-ffp-contract=off for this file; AVX2 is compiled without FMA anyway), so all round alike. AVX-512
// (8 lanes) took 6-15 % less time per step than AVX2 on settled 3k and 10k beds, 1 thread (bench/bench_isa.cpp).
using BatchFn = void (*)(const PairConstants&, ContactBatch&, std::size_t, double, bool);
template <bool Roll, CohesionModel Coh, bool Wall, bool Torque>
void batch_sse2(const PairConstants& pc, ContactBatch& b, std::size_t count, double dt, bool reduce) {
  if (reduce) batch_body<Roll, Coh, true, Wall, Torque>(pc, b, count, dt);
  else batch_body<Roll, Coh, false, Wall, Torque>(pc, b, count, dt);
}
template <bool Roll, CohesionModel Coh, bool Wall, bool Torque>
__attribute__((target("avx2"))) void batch_avx2(const PairConstants& pc, ContactBatch& b, std::size_t count, double dt,
                                                bool reduce) {
  if (reduce) batch_body<Roll, Coh, true, Wall, Torque>(pc, b, count, dt);
  else batch_body<Roll, Coh, false, Wall, Torque>(pc, b, count, dt);
}
template <bool Roll, CohesionModel Coh, bool Wall, bool Torque>
__attribute__((target("avx512f"))) void batch_avx512(const PairConstants& pc, ContactBatch& b, std::size_t count,
                                                     double dt, bool reduce) {
  if (reduce) batch_body<Roll, Coh, true, Wall, Torque>(pc, b, count, dt);
  else batch_body<Roll, Coh, false, Wall, Torque>(pc, b, count, dt);
}
template <bool Roll, CohesionModel Coh, bool Wall, bool Torque = false>
BatchFn pick(BatchIsa isa) {
  switch (isa) {
    case BatchIsa::kAvx512: return &batch_avx512<Roll, Coh, Wall, Torque>;
    case BatchIsa::kAvx2: return &batch_avx2<Roll, Coh, Wall, Torque>;
    default: return &batch_sse2<Roll, Coh, Wall, Torque>;
  }
}

/// [wall][rolling none, EPSD2 rotation memory, EPSD2 torque memory][cohesion none, SJKR, SJKR2] for one
/// instruction set.
struct KernelTable {
  BatchFn fn[2][3][3];
  explicit KernelTable(BatchIsa isa)
      : fn{{{pick<false, CohesionModel::kNone, false>(isa), pick<false, CohesionModel::kSjkr, false>(isa),
             pick<false, CohesionModel::kSjkr2, false>(isa)},
            {pick<true, CohesionModel::kNone, false>(isa), pick<true, CohesionModel::kSjkr, false>(isa),
             pick<true, CohesionModel::kSjkr2, false>(isa)},
            {pick<true, CohesionModel::kNone, false, true>(isa), pick<true, CohesionModel::kSjkr, false, true>(isa),
             pick<true, CohesionModel::kSjkr2, false, true>(isa)}},
           {{pick<false, CohesionModel::kNone, true>(isa), pick<false, CohesionModel::kSjkr, true>(isa),
             pick<false, CohesionModel::kSjkr2, true>(isa)},
            {pick<true, CohesionModel::kNone, true>(isa), pick<true, CohesionModel::kSjkr, true>(isa),
             pick<true, CohesionModel::kSjkr2, true>(isa)},
            {pick<true, CohesionModel::kNone, true, true>(isa), pick<true, CohesionModel::kSjkr, true, true>(isa),
             pick<true, CohesionModel::kSjkr2, true, true>(isa)}}} {}
};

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
  const int ci = c == CohesionModel::kSjkr ? 1 : c == CohesionModel::kSjkr2 ? 2 : 0;
  const int ri = r != RollingModel::kEpsd2 ? 0 : (pc.rolling_history_mode == 1 ? 2 : 1);
  tables[static_cast<int>(batch_isa())].fn[wall ? 1 : 0][ri][ci](pc, b, count, dt, reduce);
}

}  // namespace dd::contact
