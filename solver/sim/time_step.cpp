// The time step of Simulation::advance(), stage by stage: drift (first half kick and drift), the overlap guard and
// the rebuild check, pair forces, the reduction of the threads' partial sums, wall forces, the second half kick;
// then the call's wall forces and overlap. One TimeStep object is one call; its stages run in every thread of the
// team, the object holding what the team shares.
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <omp.h>

#include "solver/contact/contact_batch.hpp"
#include "solver/core/errors.hpp"
#include "solver/sim/simulation.hpp"

namespace dd {

using contact::ContactGeometry;
using contact::ContactHistory;
using contact::ContactMotion;

/// Contact test of particle i with wall wi (closest point, seams of a wall group) and its history slot: returns
/// the slot of a touching contact (a new one gets fresh history), or -1 when not touching (its slot is cleared).
/// `d` and `dist2` return the vector from the closest point to the centre and its squared length.
inline int Simulation::wall_contact_slot(std::size_t i, std::size_t wi, Vec3& d, double& dist2) {
  const double r = xr_[i].r;
  const Vec3 xi = packed_position(i);
  WallSlots& slots = p_.wall_contacts[i];
  const auto& walls = setup_.walls;
  const RectWall& w = walls[wi];
  const int wid = static_cast<int>(wi);
  int slot = -1;
  for (int s = 0; s < kWallSlots; ++s)
    if (slots[s].wall == wid) slot = s;
  bool touching = false;
  dist2 = 0;
  if (w.active) {
    bool inside = true;
    const Vec3 q = w.closest_point(xi, &inside);
    d = xi - q;
    dist2 = d.squaredNorm();
    touching = dist2 < r * r && dist2 > 0;
    if (touching && !inside && w.seam_group >= 0) {
      for (std::size_t o = 0; o < walls.size(); ++o)
        if (o != wi && walls[o].active && walls[o].seam_group == w.seam_group && walls[o].projects_inside(xi))
          touching = false;
    }
  }
  if (!touching) {
    if (slot >= 0) slots[slot] = WallContactSlot{};
    return -1;
  }
  if (slot < 0) {
    for (int s = 0; s < kWallSlots && slot < 0; ++s)
      if (slots[s].wall < 0) slot = s;
    if (slot < 0) {
      std::ostringstream os;
      os << "particle " << p_.id[i] << " touches more than " << kWallSlots << " walls at " << xi.transpose();
      throw PhysicsError(os.str());
    }
    slots[slot].wall = wid;
    slots[slot].history = ContactHistory{};
  }
  return slot;
}

template <RollingModel R, class WallCoh>
void Simulation::wall_forces_impl(std::size_t i, int thread, Vec3& f, Vec3& t, double& max_ov) {
  const double r = p_.radius[i];
  WallSlots& slots = p_.wall_contacts[i];
  const auto& walls = setup_.walls;
  for (auto c = wall_offsets_[i]; c < wall_offsets_[i + 1]; ++c) {
    const auto wi = static_cast<std::size_t>(wall_candidates_[static_cast<std::size_t>(c)]);
    const RectWall& w = walls[wi];
    Vec3 d;
    double dist2 = 0;
    const int slot = wall_contact_slot(i, wi, d, dist2);
    if (slot < 0) continue;
    const double dist = std::sqrt(dist2);
    const contact::PairConstants& pc = setup_.wall_materials[static_cast<std::size_t>(w.material)];
    ContactGeometry geo;
    geo.n = contact::unit_normal(d, dist);
    geo.delta = r - dist;
    geo.r_eff = r;
    geo.m_eff = p_.mass[i];
    geo.lever_i = dist;
    geo.lever_j = 0.0;
    geo.cohesion_area = WallCoh::wall_area(dist, r);
    geo.rolling_inertia = contact::rolling_inertia_wall(p_.mass[i], r);
    const ContactMotion mo{packed_velocity(i), packed_omega(i), Vec3::Zero()};
    double no_state = 0.0;  // wall contacts keep no model state (cohesion_model.hpp)
    const auto res = contact::evaluate_contact_model<R, WallCoh>(pc, geo, mo, slots[slot].history, no_state,
                                                                 setup_.dt_s, setup_.cohesion_reduces_limits);
    f += res.force_i;
    t += res.torque_i;
    thread_wall_f_[thread][wi] -= res.force_i;
    max_ov = std::max(max_ov, geo.delta / r);
  }
}

template <RollingModel R, class Coh, class Bridge>
class Simulation::TimeStep {
 public:
  TimeStep(Simulation& sim, bool kick, bool drift, std::int64_t steps, double overlap_limit);
  /// Runs the steps in one parallel region (or directly with one thread); returns the completed steps.
  std::int64_t run();

 private:
  using WallCoh = typename Coh::Wall;
  static constexpr bool kBeyondContact = Bridge::kReach == contact::Reach::kBeyondContact;
  /// Where one thread adds its pair forces: its own rows [row_begin, row_end) straight into the particle arrays,
  /// partners in higher threads' rows into Fx/Tx (its buffer, or the particle arrays with one thread).
  struct PairSums {
    std::size_t row_begin, row_end;
    Vec3 *F, *T, *Fx, *Tx;
  };

  void thread_body();
  void rows_of(std::size_t t, std::size_t& lo, std::size_t& hi) const;
  void kick_half(std::size_t i, int halves = 1);
  void drift_rows(int tid, std::size_t lo, std::size_t hi, std::int64_t step);
  bool stop_before_forces(int tid, std::int64_t step);
  PairSums begin_force_sums(int tid);
  void pair_forces_batch(int tid, const PairSums& ps, double& max_ov);
  void pair_forces_scalar(const PairSums& ps, double& max_ov);
  void add_lower_threads(int tid, std::size_t i);
  void wall_forces_batch(int tid, std::size_t lo, std::size_t hi, bool kick_now, double& max_ov);
  void wall_forces_scalar(int tid, std::size_t lo, std::size_t hi, bool kick_now, double& max_ov);
  std::int64_t finish();

  Simulation& s_;
  const bool kick_, drift_;
  const std::int64_t steps_;
  const double overlap_limit_;
  const std::size_t n_;
  const double half_, dt_;
  const Vec3 g_;
  const int nt_;
  const contact::PairConstants pc_;
  const bool reduce_, keep_shear_;
  const contact::CapillaryConstants cap_;
  const double trigger_;  // (skin/2)^2
  bool use_batch_ = false, use_wall_batch_ = false, rows_valid_ = false;
  // Shared by the team. A flag is set only by the step that ends the call (a rebuild is due), so the steps before it
  // need no reset. Each thread's overlap of step s goes to thread_overlap_[].v[s & 1]: a step fills its own while
  // the threads still read the previous one's (stop_before_forces).
  int need_rebuild_ = 0;
  std::int64_t completed_ = 0;  // steps with forces and kick done (written by thread 0)
  bool stopped_after_drift_ = false;
  std::int64_t violation_step_ = -1;
  double violation_ov_ = 0.0;
};

template <RollingModel R, class Coh, class Bridge>
Simulation::TimeStep<R, Coh, Bridge>::TimeStep(Simulation& sim, bool kick, bool drift, std::int64_t steps,
                                               double overlap_limit)
    : s_(sim), kick_(kick), drift_(drift), steps_(steps), overlap_limit_(overlap_limit), n_(sim.p_.size()),
      half_(0.5 * sim.setup_.dt_s), dt_(sim.setup_.dt_s), g_(sim.setup_.gravity), nt_(sim.setup_.threads),
      pc_(sim.setup_.particle_pair), reduce_(sim.setup_.cohesion_reduces_limits),
      keep_shear_(sim.setup_.shear_memory_until_rebuild), cap_(sim.setup_.capillary),
      trigger_(0.25 * sim.setup_.skin_m * sim.setup_.skin_m) {
  if (steps > 1 && !(kick && drift)) throw std::logic_error("Simulation::advance: several steps need kick and drift");
  use_batch_ = Coh::kBatch && WallCoh::kBatch && contact::batch_supported(R, pc_, kBeyondContact);
  use_wall_batch_ = use_batch_;
  for (const auto& wm : sim.setup_.wall_materials)
    use_wall_batch_ = use_wall_batch_ && contact::batch_supported(R, wm, false);
  if (use_batch_ && sim.thread_batch_.size() != static_cast<std::size_t>(nt_))
    sim.thread_batch_.resize(static_cast<std::size_t>(nt_));
  sim.thread_overlap_.resize(static_cast<std::size_t>(nt_));
  // Every per-particle phase (drift, walls, kick) takes the rows the pair walk gives each thread, so a thread
  // mostly reads back lines it wrote itself: with the even split of `omp for` the walls and the drift of about a
  // fifth of the particles ran on the other core than their pair rows (small.toml's speed case, 2 threads).
  const auto& rows = sim.nlist_.thread_rows;
  rows_valid_ = rows.size() == static_cast<std::size_t>(nt_) + 1 && rows[0] == 0 && rows.back() == n_;
}

template <RollingModel R, class Coh, class Bridge>
void Simulation::TimeStep<R, Coh, Bridge>::rows_of(std::size_t t, std::size_t& lo, std::size_t& hi) const {
  if (rows_valid_) {
    lo = s_.nlist_.thread_rows[t];
    hi = s_.nlist_.thread_rows[t + 1];
  } else {
    lo = n_ * t / static_cast<std::size_t>(nt_);
    hi = n_ * (t + 1) / static_cast<std::size_t>(nt_);
  }
}

// The body of one thread. With one thread it is called directly: even a one-thread parallel region costs about
// 2 us to enter and leave (libgomp, this machine), 3 % of a step of small.toml's speed case. The barriers (a team of
// one does not wait) and the omp atomic inside are then orphaned constructs of a team of one, as the standard
// allows; not so inside another team's region (a caller's own OpenMP threads), where an OpenMP barrier would bind
// to that team, so there the region is kept.
//
// The barriers are barrier_'s (sim/team_barrier.hpp): two OpenMP barriers cost 3.2 us on this machine, a tenth of
// a 2-thread step of small.toml's speed case.
template <RollingModel R, class Coh, class Bridge>
std::int64_t Simulation::TimeStep<R, Coh, Bridge>::run() {
  s_.barrier_.reset(nt_);
  if (nt_ == 1 && !omp_in_parallel()) {
    thread_body();
  } else {
#pragma omp parallel num_threads(nt_)
    thread_body();
  }
  return finish();
}

// `steps_` > 1 holds the region over that many steps (one fork and join instead of one a step; rebuilds and the
// run's bookkeeping happen outside it). A step needs no barrier at its end: the next one's drift writes only the
// thread's own rows, which no other thread reads before the barrier after the drift.
template <RollingModel R, class Coh, class Bridge>
void Simulation::TimeStep<R, Coh, Bridge>::thread_body() {
  Simulation& sim = s_;
  const int tid = omp_get_thread_num();
  std::size_t own_lo, own_hi;
  rows_of(static_cast<std::size_t>(tid), own_lo, own_hi);
  // Inside the call the packed copies are the state (position in xr_, velocities in vm_: one copy for the drift to
  // stream instead of two); the particle arrays are the state between calls, so they are read here and written
  // back at the end. Without a drift the pair walk follows at once and reads other threads' rows: hence the barrier.
  for (std::size_t i = own_lo; i < own_hi; ++i) {
    sim.xr_[i] = sim.packed(i);
    sim.vm_[i] = sim.packed_motion(i);
  }
  if (!drift_) sim.barrier_.wait(tid);
  for (std::int64_t step = 0; step < steps_; ++step) {
    double max_ov = 0.0;  // largest overlap / radius of this thread's contacts in the step
    // The second half kick of every step but the call's last is deferred to the next step's drift, where it runs
    // just before that step's first half kick: the same two additions in the same order (the forces do not change
    // in between), so the same bits, and one pass over the velocities a step instead of two.
    const bool kick_now = kick_ && step == steps_ - 1;
    if (drift_) drift_rows(tid, own_lo, own_hi, step);
    if (stop_before_forces(tid, step)) {
      if (tid == 0) stopped_after_drift_ = true;
      break;
    }
    const PairSums ps = begin_force_sums(tid);
    if (use_batch_) pair_forces_batch(tid, ps, max_ov);
    else pair_forces_scalar(ps, max_ov);
    sim.barrier_.wait(tid);
    if (use_wall_batch_) wall_forces_batch(tid, own_lo, own_hi, kick_now, max_ov);
    else wall_forces_scalar(tid, own_lo, own_hi, kick_now, max_ov);
    sim.thread_overlap_[static_cast<std::size_t>(tid)].v[step & 1] = max_ov;
    if (tid == 0) completed_ = step + 1;
  }
  for (std::size_t i = own_lo; i < own_hi; ++i) {
    sim.p_.x[i] = sim.packed_position(i);
    sim.p_.v[i] = sim.packed_velocity(i);
    sim.p_.w[i] = sim.packed_omega(i);
  }
}

// `halves` (1 or 2) half kicks v += (F/m + g) dt/2, w += T (dt/2 / I) in a row with the same forces, component by
// component as Eigen forms them (written out: Eigen's 3-vector expressions were not inlined here). Two in a row
// give the same bits as two separate calls; the increments are formed once and the velocities stay in registers.
template <RollingModel R, class Coh, class Bridge>
inline void Simulation::TimeStep<R, Coh, Bridge>::kick_half(std::size_t i, int halves) {
  Simulation& sim = s_;
  PairMotion& mo = sim.vm_[i];
  const double* f = sim.p_.f[i].data();
  const double* t = sim.p_.t[i].data();
  const double half = half_;
  const double im = sim.p_.inv_mass[i], c = mo.inv_inertia * half;
  const double ax = (f[0] * im + g_.x()) * half, ay = (f[1] * im + g_.y()) * half, az = (f[2] * im + g_.z()) * half;
  const double bx = t[0] * c, by = t[1] * c, bz = t[2] * c;
  double vx = mo.vx, vy = mo.vy, vz = mo.vz, wx = mo.wx, wy = mo.wy, wz = mo.wz;
  for (int h = 0; h < halves; ++h) {
    vx += ax;
    vy += ay;
    vz += az;
    wx += bx;
    wy += by;
    wz += bz;
  }
  mo.vx = vx;
  mo.vy = vy;
  mo.vz = vz;
  mo.wx = wx;
  mo.wy = wy;
  mo.wz = wz;
}

/// The deferred second half kick of the previous step (none in the call's first), the first half kick and the drift
/// of the thread's rows; clears their forces for the pair loop; flags a rebuild when a particle moved more than half
/// the skin. Ends with the barrier after which all positions are new and need_rebuild_ is the same in every thread.
template <RollingModel R, class Coh, class Bridge>
void Simulation::TimeStep<R, Coh, Bridge>::drift_rows(int tid, std::size_t lo, std::size_t hi, std::int64_t step) {
  Simulation& sim = s_;
  const double dt = dt_, trigger = trigger_;
  int moved_far = 0;
  const bool deferred_kick = step > 0;  // steps_ > 1 implies kick
  for (std::size_t i = lo; i < hi; ++i) {
    kick_half(i, deferred_kick ? 2 : 1);
    double* x = &sim.xr_[i].x;
    const double* v = &sim.vm_[i].vx;
    const double* xr = sim.x_ref_[i].data();
    x[0] += v[0] * dt;
    x[1] += v[1] * dt;
    x[2] += v[2] * dt;
    sim.p_.f[i] = Vec3::Zero();
    sim.p_.t[i] = Vec3::Zero();
    const double ex = x[0] - xr[0], ey = x[1] - xr[1], ez = x[2] - xr[2];
    if (!((ex * ex + ey * ey) + ez * ez <= trigger)) moved_far = 1;  // NaN also rebuilds
  }
  if (moved_far) {
#pragma omp atomic write
    need_rebuild_ = 1;
  }
  sim.barrier_.wait(tid);
}

/// The guards before the forces of a step: a rebuild is due, or the previous step's overlap exceeded the limit
/// (every thread's overlap of that step is complete after the drift's barrier, so all threads decide the same).
template <RollingModel R, class Coh, class Bridge>
bool Simulation::TimeStep<R, Coh, Bridge>::stop_before_forces(int tid, std::int64_t step) {
  bool stop = need_rebuild_ != 0;
  if (step > 0 && overlap_limit_ < kNoOverlapLimit) {
    double prev = 0.0;
    for (const auto& slot : s_.thread_overlap_) prev = std::max(prev, slot.v[(step - 1) & 1]);
    if (prev > overlap_limit_) {
      stop = true;
      if (tid == 0) {
        violation_step_ = step - 1;
        violation_ov_ = prev;
      }
    }
  }
  return stop;
}

// Each thread adds the forces on its own rows straight into the particle arrays, and those on partners in higher
// threads' rows (j >= row_end; the list holds j > i only) into a private buffer, which the partner's owner adds in
// add_lower_threads(). The owner is the highest thread that reaches a particle, so the sum is formed as
// (S_0 + ... + S_{owner-1}) + S_owner: the same bits as adding the threads' sums in thread order, whatever the
// scheduling. A shared partner's force then crosses the cores once a step (buffer to owner) instead of twice (the
// owner's cleared line to the writer and back), and every thread but the last writes its own rows in place.
//
// No barrier follows: until the one after the pair loop each thread writes only its own rows' forces, its own
// buffers and history entries, and reads what no thread writes.
template <RollingModel R, class Coh, class Bridge>
typename Simulation::TimeStep<R, Coh, Bridge>::PairSums Simulation::TimeStep<R, Coh, Bridge>::begin_force_sums(
    int tid) {
  Simulation& sim = s_;
  PairSums ps;
  ps.row_begin = sim.nlist_.thread_rows[static_cast<std::size_t>(tid)];
  ps.row_end = sim.nlist_.thread_rows[static_cast<std::size_t>(tid) + 1];
  ps.F = sim.p_.f.data();
  ps.T = sim.p_.t.data();
  ps.Fx = ps.F;
  ps.Tx = ps.T;
  if (nt_ > 1) {
    // Only rows [row_end, thread_hi[tid]) of the buffer are written; the rest is neither cleared nor read.
    const std::size_t hi = sim.nlist_.thread_hi[static_cast<std::size_t>(tid)];
    if (hi > ps.row_end) {
      sim.thread_f_[tid].resize(n_);
      sim.thread_t_[tid].resize(n_);
      std::fill(sim.thread_f_[tid].begin() + ps.row_end, sim.thread_f_[tid].begin() + hi, Vec3::Zero());
      std::fill(sim.thread_t_[tid].begin() + ps.row_end, sim.thread_t_[tid].begin() + hi, Vec3::Zero());
      ps.Fx = sim.thread_f_[tid].data();
      ps.Tx = sim.thread_t_[tid].data();
    }
  }
  if (!drift_) {  // the drift clears them otherwise
    std::fill(sim.p_.f.begin() + ps.row_begin, sim.p_.f.begin() + ps.row_end, Vec3::Zero());
    std::fill(sim.p_.t.begin() + ps.row_begin, sim.p_.t.begin() + ps.row_end, Vec3::Zero());
  }
  std::fill(sim.thread_wall_f_[tid].begin(), sim.thread_wall_f_[tid].end(), Vec3::Zero());
  return ps;
}

/// The pair forces through the batch kernel (contact_batch.hpp): touching entries are gathered in list order,
/// evaluated a batch at a time, and their forces added in list order, so every sum is formed as in the scalar loop.
template <RollingModel R, class Coh, class Bridge>
void Simulation::TimeStep<R, Coh, Bridge>::pair_forces_batch(int tid, const PairSums& ps, double& max_ov) {
  Simulation& sim = s_;
  const contact::PairConstants& pc = pc_;
  const double dt = dt_;
  const bool reduce = reduce_, keep_shear = keep_shear_;
  const std::size_t row_begin = ps.row_begin, row_end = ps.row_end;
  Vec3* F = ps.F;
  Vec3* T = ps.T;
  Vec3* Fx = ps.Fx;
  Vec3* Tx = ps.Tx;
  contact::ContactBatch& B = sim.thread_batch_[static_cast<std::size_t>(tid)];
  std::int32_t bi[contact::kBatch], bj[contact::kBatch];
  std::int64_t bk[contact::kBatch];
  std::size_t count = 0;
  auto flush = [&]() {
    contact::evaluate_contact_batch(R, contact::model_id<Coh>(contact::CohesionModels{}), pc, B, count, dt, reduce);
    for (std::size_t c = 0; c < count; ++c) {
      const auto i = static_cast<std::size_t>(bi[c]), j = static_cast<std::size_t>(bj[c]);
      ContactHistory& h = sim.nlist_.history[static_cast<std::size_t>(bk[c])];
      h.shear = Vec3(B.sx[c], B.sy[c], B.sz[c]);
      if constexpr (R == RollingModel::kEpsd2) h.rolling = Vec3(B.rx[c], B.ry[c], B.rz[c]);
      const Vec3 f(B.fx[c], B.fy[c], B.fz[c]);
      const bool own_j = j < row_end;
      F[i] += f;
      (own_j ? F : Fx)[j] -= f;
      T[i] += Vec3(B.tix[c], B.tiy[c], B.tiz[c]);
      (own_j ? T : Tx)[j] += Vec3(B.tjx[c], B.tjy[c], B.tjz[c]);
      max_ov = std::max(max_ov, B.ov[c]);
    }
    count = 0;
  };
  const PosRadius* xr = sim.xr_.data();
  // The arrays through local pointers and the row's own values in locals: the stores to `live` (a char, which may
  // alias anything) would otherwise make the compiler reload every array pointer and the row's values for each
  // entry. Nothing here is written by flush() (forces, torques and histories only).
  const std::int64_t* off = sim.nlist_.offsets.data();
  const std::int32_t* nbr = sim.nlist_.neighbors.data();
  unsigned char* live_of = sim.nlist_.live.data();
  ContactHistory* hist = sim.nlist_.history.data();
  const PairMotion* vm = sim.vm_.data();
  for (std::size_t i = row_begin; i < row_end; ++i) {
    const PosRadius a = xr[i];
    const double ri = a.r;
    const PairMotion& mo_i = vm[i];
    const double mi = mo_i.m;
    const double vix = mo_i.vx, viy = mo_i.vy, viz = mo_i.vz;
    const double wix = mo_i.wx, wiy = mo_i.wy, wiz = mo_i.wz;
    const std::int64_t k_end = off[i + 1];
    for (std::int64_t k = off[i]; k < k_end; ++k) {
      const auto j = static_cast<std::size_t>(nbr[k]);
      const PosRadius b = xr[j];
      // x_i - x_j and its squared norm exactly as Eigen forms them: (dx dx + dy dy) + dz dz.
      const double dxx = a.x - b.x, dxy = a.y - b.y, dxz = a.z - b.z;
      const double rj = b.r;
      const double rsum = ri + rj;
      const double dist2 = (dxx * dxx + dxy * dxy) + dxz * dxz;
      unsigned char& live = live_of[k];
      if (dist2 >= rsum * rsum) {
        // Memory cleared at separation, as in the scalar loop; entries known to be zero are not read.
        if (live) {
          ContactHistory& h = hist[k];
          if (keep_shear) h.rolling = Vec3::Zero();  // the shear spring waits for the next rebuild
          else if (h.nonzero()) h = ContactHistory{};
          live = 0;
        }
        continue;
      }
      live = 1;
      const ContactHistory& h = hist[k];
      const std::size_t c = count;
      bi[c] = static_cast<std::int32_t>(i);
      bj[c] = static_cast<std::int32_t>(j);
      bk[c] = k;
      B.dx[c] = dxx;
      B.dy[c] = dxy;
      B.dz[c] = dxz;
      B.dist2[c] = dist2;
      B.ri[c] = ri;
      B.rj[c] = rj;
      const PairMotion& mo_j = vm[j];
      B.mi[c] = mi;
      B.mj[c] = mo_j.m;
      B.vx[c] = vix - mo_j.vx;  // v_i - v_j, component by component as Eigen forms it
      B.vy[c] = viy - mo_j.vy;
      B.vz[c] = viz - mo_j.vz;
      B.wix[c] = wix;
      B.wiy[c] = wiy;
      B.wiz[c] = wiz;
      B.wjx[c] = mo_j.wx;
      B.wjy[c] = mo_j.wy;
      B.wjz[c] = mo_j.wz;
      B.sx[c] = h.shear.x();
      B.sy[c] = h.shear.y();
      B.sz[c] = h.shear.z();
      B.rx[c] = h.rolling.x();
      B.ry[c] = h.rolling.y();
      B.rz[c] = h.rolling.z();
      if (++count == contact::kBatch) flush();
    }
  }
  if (count > 0) flush();
}

/// The pair forces one contact at a time, for models without a batch kernel (and bridges beyond contact).
template <RollingModel R, class Coh, class Bridge>
void Simulation::TimeStep<R, Coh, Bridge>::pair_forces_scalar(const PairSums& ps, double& max_ov) {
  Simulation& sim = s_;
  const contact::PairConstants& pc = pc_;
  const contact::CapillaryConstants& cap = cap_;
  const double dt = dt_;
  const bool reduce = reduce_, keep_shear = keep_shear_;
  const std::size_t row_begin = ps.row_begin, row_end = ps.row_end;
  Vec3* F = ps.F;
  Vec3* T = ps.T;
  Vec3* Fx = ps.Fx;
  Vec3* Tx = ps.Tx;
  auto& nlist = sim.nlist_;
  const Particles& p = sim.p_;
  for (std::size_t i = row_begin; i < row_end; ++i) {
    const Vec3 xi = sim.packed_position(i);
    const double ri = p.radius[i];
    for (auto k = nlist.offsets[i]; k < nlist.offsets[i + 1]; ++k) {
      const auto j = static_cast<std::size_t>(nlist.neighbors[static_cast<std::size_t>(k)]);
      const Vec3 dx = xi - sim.packed_position(j);
      const double rj = p.radius[j];
      const double rsum = ri + rj;
      const double dist2 = dx.squaredNorm();
      ContactHistory& h = nlist.history[static_cast<std::size_t>(k)];
      if (dist2 >= rsum * rsum) {
        if constexpr (kBeyondContact) {
          double& state = nlist.state[static_cast<std::size_t>(k)];
          if (Bridge::holds(state)) {
            // A bridge outlives the contact: springs cleared as below, its force until it lets go.
            h.shear = Vec3::Zero();
            h.rolling = Vec3::Zero();
            const double dist = std::sqrt(dist2);
            const double fc = Bridge::force(cap, state, dist - rsum, ri, rj);
            if (fc != 0.0) {
              const Vec3 fi = (-fc / dist) * dx;
              F[i] += fi;
              (j < row_end ? F : Fx)[j] -= fi;
            }
            continue;
          }
        }
        if constexpr (Coh::kState) {  // a contact model's state ends with the contact
          double& state = nlist.state[static_cast<std::size_t>(k)];
          if (state != 0.0) state = 0.0;
        }
        // Memory cleared at separation; test first, so entries that stay apart cost no store.
        if (keep_shear) {
          if (h.rolling.x() != 0.0 || h.rolling.y() != 0.0 || h.rolling.z() != 0.0) h.rolling = Vec3::Zero();
        } else if (h.shear.x() != 0.0 || h.shear.y() != 0.0 || h.shear.z() != 0.0 || h.rolling.x() != 0.0 ||
                   h.rolling.y() != 0.0 || h.rolling.z() != 0.0) {
          h = ContactHistory{};
        }
        continue;
      }
      const double dist = std::sqrt(dist2);
      ContactGeometry geo;
      geo.n = contact::unit_normal(dx, dist);
      geo.delta = rsum - dist;
      geo.r_eff = contact::effective_radius(ri, rj);
      geo.m_eff = contact::effective_mass(p.mass[i], p.mass[j]);
      geo.lever_i = ri - 0.5 * geo.delta;
      geo.lever_j = rj - 0.5 * geo.delta;
      geo.cohesion_area = Coh::pair_area(dist, ri, rj, geo.delta, geo.r_eff);
      if constexpr (R == RollingModel::kEpsd) geo.rolling_inertia = contact::rolling_inertia(p.mass[i], ri, p.mass[j], rj);
      const ContactMotion mo{sim.packed_velocity(i) - sim.packed_velocity(j), sim.packed_omega(i), sim.packed_omega(j)};
      double no_state = 0.0;
      double& coh_state = Coh::kState ? nlist.state[static_cast<std::size_t>(k)] : no_state;
      const auto res = contact::evaluate_contact_model<R, Coh>(pc, geo, mo, h, coh_state, dt, reduce);
      if constexpr (kBeyondContact) {
        const double fc = Bridge::force(cap, nlist.state[static_cast<std::size_t>(k)], -geo.delta, ri, rj);
        const Vec3 fi = res.force_i - fc * geo.n;
        F[i] += fi;
        (j < row_end ? F : Fx)[j] -= fi;
      } else {
        F[i] += res.force_i;
        (j < row_end ? F : Fx)[j] -= res.force_i;
      }
      T[i] += res.torque_i;
      (j < row_end ? T : Tx)[j] += res.torque_j;
      max_ov = std::max(max_ov, geo.delta / std::min(ri, rj));
    }
  }
}

/// Particle i's force and torque, completed: the lower threads' buffers in thread order, then this thread's own sum
/// (begin_force_sums). Starting the sum at +0 changes no bits: a buffer's sums start at +0 too, so they are never -0.
template <RollingModel R, class Coh, class Bridge>
inline void Simulation::TimeStep<R, Coh, Bridge>::add_lower_threads(int tid, std::size_t i) {
  Simulation& sim = s_;
  Vec3 f_low = Vec3::Zero(), t_low = Vec3::Zero();
  bool any = false;
  for (int t = 0; t < tid; ++t) {
    const auto u = static_cast<std::size_t>(t);
    if (i < sim.nlist_.thread_rows[u + 1] || i >= sim.nlist_.thread_hi[u]) continue;
    f_low += sim.thread_f_[t][i];
    t_low += sim.thread_t_[t][i];
    any = true;
  }
  if (any) {
    sim.p_.f[i] = f_low + sim.p_.f[i];
    sim.p_.t[i] = t_low + sim.p_.t[i];
  }
}

/// Per particle of the thread's rows: the reduction, the wall contacts through the batch kernel (gathered and added
/// in particle and candidate order, so the per-thread wall sums are those of the scalar stage), and in the call's
/// last step the second half kick of every particle whose forces are complete.
template <RollingModel R, class Coh, class Bridge>
void Simulation::TimeStep<R, Coh, Bridge>::wall_forces_batch(int tid, std::size_t lo, std::size_t hi, bool kick_now,
                                                              double& max_ov) {
  Simulation& sim = s_;
  const contact::PairConstants& pc = pc_;
  const double dt = dt_;
  const bool reduce = reduce_;
  const std::size_t t_id = static_cast<std::size_t>(tid);
  contact::ContactBatch& B = sim.thread_batch_[t_id];
  std::int32_t bi[contact::kBatch], bw[contact::kBatch];
  ContactHistory* bh[contact::kBatch];
  std::size_t count = 0, kicked = lo;
  std::vector<Vec3>& wall_f = sim.thread_wall_f_[t_id];
  auto flush = [&]() {
    contact::evaluate_contact_batch(R, contact::model_id<WallCoh>(contact::CohesionModels{}), pc, B, count, dt, reduce,
                                  true);
    for (std::size_t c = 0; c < count; ++c) {
      const auto i = static_cast<std::size_t>(bi[c]);
      bh[c]->shear = Vec3(B.sx[c], B.sy[c], B.sz[c]);
      if constexpr (R == RollingModel::kEpsd2) bh[c]->rolling = Vec3(B.rx[c], B.ry[c], B.rz[c]);
      const Vec3 f(B.fx[c], B.fy[c], B.fz[c]);
      sim.p_.f[i] += f;
      sim.p_.t[i] += Vec3(B.tix[c], B.tiy[c], B.tiz[c]);
      wall_f[static_cast<std::size_t>(bw[c])] -= f;
      max_ov = std::max(max_ov, B.ov[c]);
    }
    count = 0;
  };
  const auto& walls = sim.setup_.walls;
  for (std::size_t i = lo; i < hi; ++i) {
    add_lower_threads(tid, i);
    const double r = sim.p_.radius[i];
    WallSlots& slots = sim.p_.wall_contacts[i];
    for (auto cw = sim.wall_offsets_[i]; cw < sim.wall_offsets_[i + 1]; ++cw) {
      // The same contact test and slot bookkeeping as wall_forces_impl; then the contact goes into the batch.
      const auto wi = static_cast<std::size_t>(sim.wall_candidates_[static_cast<std::size_t>(cw)]);
      const RectWall& w = walls[wi];
      const int wid = static_cast<int>(wi);
      Vec3 d;
      double dist2 = 0;
      const int slot = sim.wall_contact_slot(i, wi, d, dist2);
      if (slot < 0) continue;
      const contact::PairConstants& wc = sim.setup_.wall_materials[static_cast<std::size_t>(w.material)];
      const ContactHistory& h = slots[slot].history;
      const std::size_t c = count;
      bi[c] = static_cast<std::int32_t>(i);
      bw[c] = wid;
      bh[c] = &slots[slot].history;
      B.dx[c] = d.x();
      B.dy[c] = d.y();
      B.dz[c] = d.z();
      B.dist2[c] = dist2;
      B.ri[c] = r;
      B.mi[c] = sim.p_.mass[i];
      const PairMotion& mo = sim.vm_[i];
      B.vx[c] = mo.vx;
      B.vy[c] = mo.vy;
      B.vz[c] = mo.vz;
      B.wix[c] = mo.wx;
      B.wiy[c] = mo.wy;
      B.wiz[c] = mo.wz;
      B.sx[c] = h.shear.x();
      B.sy[c] = h.shear.y();
      B.sz[c] = h.shear.z();
      B.rx[c] = h.rolling.x();
      B.ry[c] = h.rolling.y();
      B.rz[c] = h.rolling.z();
      B.e_star[c] = wc.e_star;
      B.g_star[c] = wc.g_star;
      B.beta[c] = wc.beta;
      B.mu[c] = wc.friction;
      B.mu_r[c] = wc.rolling_friction;
      B.ced[c] = wc.ced_j_m3;
      B.w_coh[c] = wc.rolling_cohesion_weight;
      if (++count == contact::kBatch) flush();
    }
    if (kick_now && count == 0) {  // every force up to particle i is complete
      for (; kicked <= i; ++kicked) kick_half(kicked);
    }
  }
  if (count > 0) flush();
  if (kick_now)
    for (; kicked < hi; ++kicked) kick_half(kicked);
}

/// Per particle of the thread's rows: the reduction, the wall contacts one at a time, the second half kick.
template <RollingModel R, class Coh, class Bridge>
void Simulation::TimeStep<R, Coh, Bridge>::wall_forces_scalar(int tid, std::size_t lo, std::size_t hi, bool kick_now,
                                                               double& max_ov) {
  Simulation& sim = s_;
  for (std::size_t i = lo; i < hi; ++i) {
    add_lower_threads(tid, i);
    if (sim.wall_offsets_[i + 1] > sim.wall_offsets_[i])
      sim.wall_forces_impl<R, WallCoh>(i, tid, sim.p_.f[i], sim.p_.t[i], max_ov);
    if (kick_now) kick_half(i);
  }
}

/// After the region: what the next call must do first, the last completed step's wall forces and overlap (a step
/// stopped after its drift has touched neither), and the first step over the overlap limit.
template <RollingModel R, class Coh, class Bridge>
std::int64_t Simulation::TimeStep<R, Coh, Bridge>::finish() {
  Simulation& sim = s_;
  sim.drift_pending_ = stopped_after_drift_;
  sim.rebuild_pending_ = stopped_after_drift_ && need_rebuild_ != 0;
  sim.overlap_step_in_call_ = -1;
  if (completed_ == 0) return 0;
  for (std::size_t w = 0; w < sim.wall_force_.size(); ++w) {
    Vec3 s = Vec3::Zero();
    for (int t = 0; t < nt_; ++t) s += sim.thread_wall_f_[t][w];
    sim.wall_force_[w] = s;
  }
  double last = 0.0;
  for (const auto& slot : sim.thread_overlap_) last = std::max(last, slot.v[(completed_ - 1) & 1]);
  sim.max_overlap_fraction_ = last;
  if (violation_step_ < 0 && last > overlap_limit_) {
    violation_step_ = completed_ - 1;
    violation_ov_ = last;
  }
  sim.overlap_step_in_call_ = violation_step_;
  sim.overlap_in_call_ = violation_ov_;
  return completed_;
}

std::int64_t Simulation::advance(bool kick, bool drift, std::int64_t steps, double overlap_limit) {
  std::int64_t done = 0;
  contact::dispatch_models(setup_.rolling, setup_.cohesion, setup_.capillary.model, [&](auto r, auto c, auto b) {
    constexpr RollingModel R = decltype(r)::value;
    done = TimeStep<R, decltype(c), decltype(b)>(*this, kick, drift, steps, overlap_limit).run();
  });
  return done;
}

}  // namespace dd
