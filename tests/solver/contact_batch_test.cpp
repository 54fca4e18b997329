// The batch kernel (contact/contact_batch.hpp) against the scalar contact law (contact_law.hpp), lane by lane and
// bit for bit, under every instruction set this CPU runs: the solver's results must not depend on which one the
// dispatcher picks, nor on whether a contact goes through the batch or the scalar path.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "solver/contact/contact_batch.hpp"
#include "solver/contact/contact_law.hpp"
#include "tests/solver/test_support.hpp"

using namespace dd;
using contact::BatchIsa;

namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// One contact's inputs, drawn so that some lanes stick and some slide (large stored springs), in both families.
struct Lane {
  Vec3 d;  // x_i - x_j (pairs) or x_i - closest wall point
  double ri, rj, mi, mj;
  Vec3 v, wi, wj;
  contact::ContactHistory h;
  bool big_spring;
};

std::vector<Lane> draw_lanes(std::size_t n, bool wall, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), r(0.0024, 0.003);
  std::vector<Lane> lanes(n);
  for (auto& l : lanes) {
    l.ri = r(rng);
    l.rj = wall ? 0.0 : r(rng);
    const double reach = wall ? l.ri : l.ri + l.rj;
    Vec3 dir(u(rng), u(rng), u(rng));
    dir.normalize();
    l.d = (reach * (1.0 - 0.02 * (0.5 + 0.5 * u(rng)))) * dir;  // overlaps up to 2 % of the reach
    l.mi = 2083.0 * 4.0 / 3.0 * M_PI * l.ri * l.ri * l.ri;
    l.mj = wall ? 0.0 : 2083.0 * 4.0 / 3.0 * M_PI * l.rj * l.rj * l.rj;
    l.v = Vec3(u(rng), u(rng), u(rng)) * 0.3;
    l.wi = Vec3(u(rng), u(rng), u(rng)) * 50.0;
    l.wj = wall ? Vec3(Vec3::Zero()) : Vec3(Vec3(u(rng), u(rng), u(rng)) * 50.0);
    l.big_spring = u(rng) > 0;
    const double spring = l.big_spring ? 1e-4 : 1e-6;  // 1e-4 m exceeds the Coulomb cap: the lane slides
    l.h.shear = Vec3(u(rng), u(rng), u(rng)) * spring;
    l.h.rolling = Vec3(u(rng), u(rng), u(rng)) * (u(rng) > 0 ? 1e-3 : 1.0);
  }
  return lanes;
}

struct Expected {
  contact::ContactResult res;
  contact::ContactHistory h;
  double ov;
};

template <RollingModel R, CohesionModel C>
Expected scalar(const contact::PairConstants& pc, const Lane& l, bool wall, double dt, bool reduce) {
  const double dist = std::sqrt(l.d.squaredNorm());
  contact::ContactGeometry geo;
  geo.n = contact::unit_normal(l.d, dist);
  if (wall) {  // as Simulation::wall_forces_impl
    geo.delta = l.ri - dist;
    geo.r_eff = l.ri;
    geo.m_eff = l.mi;
    geo.lever_i = dist;
    geo.lever_j = 0.0;
    geo.cohesion_area = contact::wall_cohesion_area<C>(dist, l.ri);
  } else {  // as the scalar pair loop of Simulation::TimeStep (sim/time_step.cpp)
    geo.delta = l.ri + l.rj - dist;
    geo.r_eff = contact::effective_radius(l.ri, l.rj);
    geo.m_eff = contact::effective_mass(l.mi, l.mj);
    geo.lever_i = l.ri - 0.5 * geo.delta;
    geo.lever_j = l.rj - 0.5 * geo.delta;
    geo.cohesion_area = contact::pair_cohesion_area<C>(dist, l.ri, l.rj, geo.delta, geo.r_eff);
  }
  Expected e;
  e.h = l.h;
  e.res = contact::evaluate_contact<R, C>(pc, geo, contact::ContactMotion{l.v, l.wi, l.wj}, e.h, dt, reduce);
  e.ov = geo.delta / (wall ? l.ri : std::min(l.ri, l.rj));
  return e;
}

template <RollingModel R, CohesionModel C>
void check_family(BatchIsa isa, bool wall, bool reduce, RollingHistory history_mode) {
  test::Material m;
  m.friction = 0.5;
  m.rolling_friction = 0.3;
  m.restitution = 0.2;
  m.ced = 7e5;
  contact::PairConstants pc = test::constants(m, m);
  pc.rolling_history = history_mode;  // the rotation or the projected torque (contact.rolling_history)
  const double dt = 1.35e-5;
  std::mt19937_64 rng(20261213 + static_cast<int>(R) * 7 + static_cast<int>(C) * 3 + (wall ? 1 : 0));
  // A full batch and a partial one: the vector loop's remainder lanes must agree too.
  for (std::size_t count : {contact::kBatch, std::size_t{13}}) {
    const std::vector<Lane> lanes = draw_lanes(count, wall, rng);
    contact::ContactBatch b{};
    for (std::size_t c = 0; c < count; ++c) {
      const Lane& l = lanes[c];
      b.dx[c] = l.d.x(), b.dy[c] = l.d.y(), b.dz[c] = l.d.z(), b.dist2[c] = l.d.squaredNorm();
      b.ri[c] = l.ri, b.rj[c] = l.rj, b.mi[c] = l.mi, b.mj[c] = l.mj;
      b.vx[c] = l.v.x(), b.vy[c] = l.v.y(), b.vz[c] = l.v.z();
      b.wix[c] = l.wi.x(), b.wiy[c] = l.wi.y(), b.wiz[c] = l.wi.z();
      b.wjx[c] = l.wj.x(), b.wjy[c] = l.wj.y(), b.wjz[c] = l.wj.z();
      b.sx[c] = l.h.shear.x(), b.sy[c] = l.h.shear.y(), b.sz[c] = l.h.shear.z();
      b.rx[c] = l.h.rolling.x(), b.ry[c] = l.h.rolling.y(), b.rz[c] = l.h.rolling.z();
      b.e_star[c] = pc.e_star, b.g_star[c] = pc.g_star, b.beta[c] = pc.beta, b.mu[c] = pc.friction;
      b.mu_r[c] = pc.rolling_friction, b.ced[c] = pc.ced_j_m3, b.w_coh[c] = pc.rolling_cohesion_weight;
    }
    contact::force_batch_isa(isa);
    contact::evaluate_contact_batch(R, C, pc, b, count, dt, reduce, wall);
    contact::force_batch_isa(std::nullopt);
    int slid = 0;
    for (std::size_t c = 0; c < count; ++c) {
      const Expected e = scalar<R, C>(pc, lanes[c], wall, dt, reduce);
      INFO("isa " << contact::to_string(isa) << ", wall " << wall << ", reduce " << reduce << ", history "
                  << to_string(history_mode) << ", lane " << c << " of " << count);
      const double got[] = {b.fx[c],  b.fy[c],  b.fz[c], b.tix[c], b.tiy[c],
                            b.tiz[c], b.sx[c], b.sy[c], b.sz[c],  b.ov[c]};
      const double want[] = {e.res.force_i.x(), e.res.force_i.y(), e.res.force_i.z(), e.res.torque_i.x(),
                             e.res.torque_i.y(), e.res.torque_i.z(), e.h.shear.x(), e.h.shear.y(), e.h.shear.z(), e.ov};
      for (int q = 0; q < 10; ++q) {
        INFO("quantity " << q << ": batch " << got[q] << ", scalar " << want[q]);
        CHECK(same_bits(got[q], want[q]));
      }
      if (!wall) {
        CHECK(same_bits(b.tjx[c], e.res.torque_j.x()));
        CHECK(same_bits(b.tjy[c], e.res.torque_j.y()));
        CHECK(same_bits(b.tjz[c], e.res.torque_j.z()));
      }
      if constexpr (R == RollingModel::kEpsd2) {
        CHECK(same_bits(b.rx[c], e.h.rolling.x()));
        CHECK(same_bits(b.ry[c], e.h.rolling.y()));
        CHECK(same_bits(b.rz[c], e.h.rolling.z()));
      }
      slid += lanes[c].big_spring && e.h.shear.norm() < 0.5 * lanes[c].h.shear.norm();
    }
    CHECK(slid > 0);  // the draw reaches the Coulomb cap in some lanes, so both branches are compared
  }
}

template <RollingModel R>
void check_rolling(BatchIsa isa, RollingHistory history_mode = RollingHistory::kRotation) {
  for (bool wall : {false, true})
    for (bool reduce : {false, true}) {
      check_family<R, CohesionModel::kNone>(isa, wall, reduce, history_mode);
      check_family<R, CohesionModel::kSjkr>(isa, wall, reduce, history_mode);
      check_family<R, CohesionModel::kSjkr2>(isa, wall, reduce, history_mode);
    }
}

}  // namespace

TEST_CASE("batch kernel equals the scalar contact law bit for bit under every instruction set", "[contact][batch]") {
  int tested = 0;
  for (BatchIsa isa : {BatchIsa::kSse2, BatchIsa::kAvx2, BatchIsa::kAvx512}) {
    if (!contact::batch_isa_supported(isa)) {
      WARN("this CPU does not run the " << contact::to_string(isa) << " kernel: not compared");
      continue;
    }
    check_rolling<RollingModel::kNone>(isa);
    check_rolling<RollingModel::kEpsd2>(isa, RollingHistory::kRotation);
    check_rolling<RollingModel::kEpsd2>(isa, RollingHistory::kTorqueProjected);
    ++tested;
  }
  CHECK(tested >= 1);
}

TEST_CASE("forcing an instruction set the CPU lacks is refused, and the automatic choice is the widest",
          "[contact][batch]") {
  contact::force_batch_isa(std::nullopt);
  const BatchIsa automatic = contact::batch_isa();
  CHECK(contact::batch_isa_supported(automatic));
  if (automatic == BatchIsa::kSse2) CHECK_FALSE(contact::batch_isa_supported(BatchIsa::kAvx2));
  if (automatic == BatchIsa::kAvx2) CHECK_FALSE(contact::batch_isa_supported(BatchIsa::kAvx512));
  for (BatchIsa isa : {BatchIsa::kAvx2, BatchIsa::kAvx512})
    if (!contact::batch_isa_supported(isa)) CHECK_THROWS_AS(contact::force_batch_isa(isa), std::invalid_argument);
  contact::force_batch_isa(BatchIsa::kSse2);
  CHECK(contact::batch_isa() == BatchIsa::kSse2);
  contact::force_batch_isa(std::nullopt);
  CHECK(contact::batch_isa() == automatic);
}
