#include "solver/sim/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <istream>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include <omp.h>

#include "solver/contact/contact_batch.hpp"
#include "solver/core/errors.hpp"
#include "solver/io/binary_stream.hpp"

namespace dd {

using contact::ContactGeometry;
using contact::ContactHistory;
using contact::ContactMotion;

Simulation::Simulation(SimulationSetup setup, Particles particles) : setup_(std::move(setup)), p_(std::move(particles)) {
  init();
  refresh();
}

Simulation::Simulation(SimulationSetup setup, Particles particles, NoRefresh)
    : setup_(std::move(setup)), p_(std::move(particles)) {}

Simulation Simulation::from_state(SimulationSetup setup, std::istream& in) {
  Simulation s(std::move(setup), Particles{}, NoRefresh{});
  s.load_state(in);
  s.init();
  s.build_wall_candidates(false);  // a function of x_ref_ and the skin, exactly as at the last rebuild
  return s;
}

/// The chosen models' needs (cohesion_model.hpp): per-contact state (model_state_) and the bridge reach beyond
/// contact, m. Rejects values without a registry entry and two models that both keep state.
double Simulation::choose_models() {
  double bridge_reach = 0.0;
  bool cohesion_state = false, bridge_state = false;
  contact::visit_model("contact.cohesion_model", setup_.cohesion, [&](auto m) { cohesion_state = decltype(m)::kState; },
                       contact::CohesionModels{});
  contact::visit_model("contact.capillary_model", setup_.capillary.model, [&](auto m) {
    using M = decltype(m);
    bridge_state = M::kState;
    bridge_reach = M::reach_m(setup_.capillary, max_radius_);
  }, contact::BridgeModels{});
  if (cohesion_state && bridge_state)
    throw ConfigError(std::string("contact.cohesion_model = \"") + to_string(setup_.cohesion) +
                      "\" and contact.capillary_model = \"" + to_string(setup_.capillary.model) +
                      "\" both keep per-contact state, which one contact cannot hold; choose one of them");
  model_state_ = cohesion_state || bridge_state;
  return bridge_reach;
}

void Simulation::init() {
  if (setup_.threads < 1) setup_.threads = 1;
  max_radius_ = 0.0;
  double r_min = 1e300;
  for (double r : p_.radius) {
    max_radius_ = std::max(max_radius_, r);
    r_min = std::min(r_min, r);
  }
  if (p_.size() == 0) r_min = max_radius_ = 1e-3;
  if (setup_.skin_m <= 0) setup_.skin_m = default_verlet_skin_m(r_min);
  for (const auto& w : setup_.walls)
    if (w.material < 0 || w.material >= static_cast<int>(setup_.wall_materials.size()))
      throw ConfigError("wall '" + w.name + "' names wall material " + std::to_string(w.material) +
                        " but only " + std::to_string(setup_.wall_materials.size()) + " are defined");
  // A pair enters the list if it may touch before the next rebuild (gap < skin: each particle moves less
  // than skin/2 until then) or if it may hold a capillary bridge (gap < s_rup; bridges only form on touch, so
  // a pair outside the list cannot acquire one before the next rebuild).
  const double bridge_reach = choose_models();
  pair_reach_m_ = std::max(setup_.skin_m, bridge_reach);
  cell_size_m_ = 2.0 * max_radius_ + pair_reach_m_;
  thread_f_.assign(setup_.threads, {});
  thread_t_.assign(setup_.threads, {});
  thread_wall_f_.assign(setup_.threads, std::vector<Vec3>(setup_.walls.size(), Vec3::Zero()));
  if (wall_force_.size() != setup_.walls.size()) wall_force_.assign(setup_.walls.size(), Vec3::Zero());
}

void Simulation::refresh() {
  rebuild();
  compute_forces();
}

void Simulation::set_wall_active(int wall, bool active) {
  setup_.walls.at(static_cast<std::size_t>(wall)).active = active;
  if (!active)
    for (auto& slots : p_.wall_contacts)
      for (auto& s : slots)
        if (s.wall == wall) s = WallContactSlot{};
}

void Simulation::clear_wall_memory() {
  for (auto& slots : p_.wall_contacts)
    for (auto& s : slots) s = WallContactSlot{};
}

void Simulation::rebuild() {
  rebuild_neighbor_list(p_, nlist_, cell_size_m_, setup_.domain, pair_reach_m_, setup_.threads, model_state_,
                        &nscratch_, setup_.shear_memory_until_rebuild);
  build_wall_candidates(true);  // also x_ref_ = x
  ++rebuilds_;
}

void Simulation::build_wall_candidates(bool set_ref) {
  const std::size_t n = p_.size();
  const auto& walls = setup_.walls;
  const int nt = setup_.threads;
  wall_offsets_.resize(n + 1);
  wall_offsets_[0] = 0;
  if (set_ref) x_ref_.resize(n);
  xr_.resize(n);  // filled by each advance()
  vm_.resize(n);
  // Contiguous blocks of particles per thread, concatenated in order: the same CSR as a serial pass.
  auto& part = wall_part_;
  part.resize(static_cast<std::size_t>(nt));
  std::vector<std::size_t> block_base(static_cast<std::size_t>(nt) + 1, 0);
#pragma omp parallel num_threads(nt)
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const auto team = static_cast<std::size_t>(omp_get_num_threads());
    const std::size_t lo = n * t / team, hi = n * (t + 1) / team;
    // A local, handed back before the barrier: filling part[t] in place shares its header's cache line with the
    // other thread's (see rebuild_neighbor_list).
    std::vector<std::int32_t> cand = std::move(part[t]);
    cand.clear();
    for (std::size_t i = lo; i < hi; ++i) {
      if (set_ref) x_ref_[i] = p_.x[i];
      const std::size_t first = cand.size();
      // A wall farther than r + skin/2 now cannot be touched before the next rebuild; r + skin leaves margin.
      const double reach = p_.radius[i] + setup_.skin_m;
      for (std::size_t w = 0; w < walls.size(); ++w) {
        if ((x_ref_[i] - walls[w].closest_point(x_ref_[i])).squaredNorm() < reach * reach)
          cand.push_back(static_cast<std::int32_t>(w));
      }
      wall_offsets_[i + 1] = static_cast<std::int32_t>(cand.size());  // within the block; made global below
      // Memory of a wall out of reach cannot belong to a live contact.
      for (auto& slot : p_.wall_contacts[i]) {
        if (slot.wall < 0) continue;
        bool candidate = false;
        for (std::size_t k = first; k < cand.size(); ++k) candidate |= cand[k] == slot.wall;
        if (!candidate) slot = WallContactSlot{};
      }
    }
    block_base[t + 1] = cand.size();
    part[t] = std::move(cand);
#pragma omp barrier
#pragma omp single
    {
      for (std::size_t u = 0; u < team; ++u) block_base[u + 1] += block_base[u];
      wall_candidates_.resize(block_base[team]);
    }  // the concatenation, each thread its block
    const auto base = static_cast<std::int32_t>(block_base[t]);
    for (std::size_t i = lo; i < hi; ++i) wall_offsets_[i + 1] += base;
    std::copy(part[t].begin(), part[t].end(), wall_candidates_.begin() + base);
  }
}

void Simulation::step() { run_steps(1); }

std::int64_t Simulation::run_steps(std::int64_t n, double overlap_limit) {
  overlap_step_ = -1;
  std::int64_t done = 0;
  // The clock of k steps completed by the last advance(), and the first step over the limit among them.
  auto count_steps = [&](std::int64_t k) {
    for (std::int64_t s = 0; s < k; ++s) {
      time_s_ += setup_.dt_s;
      ++steps_;
      if (s == overlap_step_in_call_ && overlap_step_ < 0) {
        overlap_step_ = steps_;
        overlap_time_s_ = time_s_;
        overlap_fraction_ = overlap_in_call_;
      }
    }
    done += k;
  };
  while (done < n) {
    // Half kick, drift, forces and second half kick of each step, in one parallel region until n steps, a due
    // rebuild or an overlap above the limit.
    count_steps(advance(true, true, n - done, overlap_limit));
    if (drift_pending_) {  // the next step has drifted: its rebuild, when due, then its forces and kick
      if (rebuild_pending_) rebuild();
      count_steps(advance(true, false, 1, overlap_limit));
    }
    if (overlap_step_ >= 0) break;
  }
  return done;
}

void Simulation::compute_forces() { advance(false, false, 1, kNoOverlapLimit); }

std::int64_t Simulation::advance(bool kick, bool drift, std::int64_t steps, double overlap_limit) {
  std::int64_t done = 0;
  contact::dispatch_models(setup_.rolling, setup_.cohesion, setup_.capillary.model, [&](auto r, auto c, auto b) {
    constexpr RollingModel R = decltype(r)::value;
    done = compute_forces_impl<R, decltype(c), decltype(b)>(kick, drift, steps, overlap_limit);
  });
  return done;
}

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
std::int64_t Simulation::compute_forces_impl(bool kick, bool drift, std::int64_t steps, double overlap_limit) {
  if (steps > 1 && !(kick && drift)) throw std::logic_error("Simulation::advance: several steps need kick and drift");
  const std::size_t n = p_.size();
  const double half = 0.5 * setup_.dt_s;
  const Vec3 g = setup_.gravity;
  const int nt = setup_.threads;
  const contact::PairConstants pc = setup_.particle_pair;
  const double dt = setup_.dt_s;
  const bool reduce = setup_.cohesion_reduces_limits;
  const bool keep_shear = setup_.shear_memory_until_rebuild;
  const contact::CapillaryConstants cap = setup_.capillary;
  constexpr bool kBeyondContact = Bridge::kReach == contact::Reach::kBeyondContact;
  using WallCoh = typename Coh::Wall;
  const bool use_batch = Coh::kBatch && WallCoh::kBatch && contact::batch_supported(R, pc, kBeyondContact);
  bool use_wall_batch = use_batch;
  for (const auto& wm : setup_.wall_materials) use_wall_batch = use_wall_batch && contact::batch_supported(R, wm, false);
  if (use_batch && thread_batch_.size() != static_cast<std::size_t>(nt)) thread_batch_.resize(static_cast<std::size_t>(nt));
  // `halves` (1 or 2) half kicks v += (F/m + g) dt/2, w += T (dt/2 / I) in a row with the same forces, component by
  // component as Eigen forms them (written out: Eigen's 3-vector expressions were not inlined here). Two in a row
  // give the same bits as two separate calls; the increments are formed once and the velocities stay in registers.
  auto kick_half = [&](std::size_t i, int halves = 1) {
    PairMotion& mo = vm_[i];
    const double* f = p_.f[i].data();
    const double* t = p_.t[i].data();
    const double im = p_.inv_mass[i], c = mo.inv_inertia * half;
    const double ax = (f[0] * im + g.x()) * half, ay = (f[1] * im + g.y()) * half, az = (f[2] * im + g.z()) * half;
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
  };
  const double trigger = 0.25 * setup_.skin_m * setup_.skin_m;  // (skin/2)^2
  // Shared by the team. A flag is set only by the step that ends the call (a rebuild is due), so the steps before it
  // need no reset. Each thread's overlap of step s goes to ov_slot[].v[s & 1]: a step fills its own while the
  // threads still read the previous one's (see the loop).
  int need_rebuild = 0;
  std::vector<OverlapSlot>& ov_slot = thread_overlap_;
  ov_slot.resize(static_cast<std::size_t>(nt));
  std::int64_t completed = 0;  // steps with forces and kick done (written by thread 0)
  bool stopped_after_drift = false;
  std::int64_t violation_step = -1;
  double violation_ov = 0.0;
  // Every per-particle phase (drift, walls, kick) takes the rows the pair walk gives each thread, so a thread
  // mostly reads back lines it wrote itself: with the even split of `omp for` the walls and the drift of about a
  // fifth of the particles ran on the other core than their pair rows (small.toml's speed case, 2 threads).
  const bool rows_valid = nlist_.thread_rows.size() == static_cast<std::size_t>(nt) + 1 && nlist_.thread_rows[0] == 0 &&
                          nlist_.thread_rows.back() == n;
  auto rows_of = [&](std::size_t t, std::size_t& lo, std::size_t& hi) {
    if (rows_valid) {
      lo = nlist_.thread_rows[t];
      hi = nlist_.thread_rows[t + 1];
    } else {
      lo = n * t / static_cast<std::size_t>(nt);
      hi = n * (t + 1) / static_cast<std::size_t>(nt);
    }
  };
  // The body of one thread. With one thread it is called directly: even a one-thread parallel region costs about
  // 2 us to enter and leave (libgomp, this machine), 3 % of a step of small.toml's speed case. The barriers (a
  // team of one does not wait) and the omp atomic inside are then orphaned constructs of a team of one, as the
  // standard allows; not so inside another team's region (a caller's own OpenMP threads), where an OpenMP barrier
  // would bind to that team, so there the region is kept.
  //
  // The barriers are barrier_'s (sim/team_barrier.hpp): two OpenMP barriers cost 3.2 us on this machine, a tenth of
  // a 2-thread step of small.toml's speed case.
  //
  // `steps` > 1 holds the region over that many steps (one fork and join instead of one a step; rebuilds and the
  // run's bookkeeping happen outside it). A step needs no barrier at its end: the next one's drift writes only the
  // thread's own rows, which no other thread reads before the barrier after the drift.
  auto per_thread = [&]() {
    const int tid = omp_get_thread_num();
    std::size_t own_lo, own_hi;
    rows_of(static_cast<std::size_t>(tid), own_lo, own_hi);
    // Inside the call the packed copies are the state (position in xr_, velocities in vm_: one copy for the drift to
    // stream instead of two); the particle arrays are the state between calls, so they are read here and written
    // back at the end. Without a drift the pair walk follows at once and reads other threads' rows: hence the barrier.
    for (std::size_t i = own_lo; i < own_hi; ++i) {
      xr_[i] = packed(i);
      vm_[i] = packed_motion(i);
    }
    if (!drift) barrier_.wait(tid);
    for (std::int64_t step = 0; step < steps; ++step) {  // (the body keeps the indentation of a single step)
    double max_ov = 0.0;  // largest overlap / radius of this thread's contacts in the step
    // The second half kick of every step but the call's last is deferred to the next step's drift, where it runs
    // just before that step's first half kick: the same two additions in the same order (the forces do not change
    // in between), so the same bits, and one pass over the velocities a step instead of two.
    const bool kick_now = kick && step == steps - 1;
    if (drift) {
      // The particles' forces are read here for the last time, so each is cleared for the pair loop too.
      int moved_far = 0;
      const bool deferred_kick = step > 0;  // steps > 1 implies kick
      for (std::size_t i = own_lo; i < own_hi; ++i) {
        kick_half(i, deferred_kick ? 2 : 1);
        double* x = &xr_[i].x;
        const double* v = &vm_[i].vx;
        const double* xr = x_ref_[i].data();
        x[0] += v[0] * dt;
        x[1] += v[1] * dt;
        x[2] += v[2] * dt;
        p_.f[i] = Vec3::Zero();
        p_.t[i] = Vec3::Zero();
        const double ex = x[0] - xr[0], ey = x[1] - xr[1], ez = x[2] - xr[2];
        if (!((ex * ex + ey * ey) + ez * ez <= trigger)) moved_far = 1;  // NaN also rebuilds
      }
      if (moved_far) {
#pragma omp atomic write
        need_rebuild = 1;
      }
      barrier_.wait(tid);
    }  // after the barrier: all positions new, need_rebuild the same in every thread
    // Also complete after it: every thread's overlap of the previous step, so all threads take the same decision.
    bool stop = need_rebuild != 0;
    if (step > 0 && overlap_limit < kNoOverlapLimit) {
      double prev = 0.0;
      for (const auto& slot : ov_slot) prev = std::max(prev, slot.v[(step - 1) & 1]);
      if (prev > overlap_limit) {
        stop = true;
        if (tid == 0) {
          violation_step = step - 1;
          violation_ov = prev;
        }
      }
    }
    if (stop) {
      if (tid == 0) stopped_after_drift = true;
      break;
    }
    // Each thread adds the forces on its own rows straight into the particle arrays, and those on partners in
    // higher threads' rows (j >= row_end; the list holds j > i only) into a private buffer, which the partner's
    // owner adds below. The owner is the highest thread that reaches a particle, so the sum is formed as
    // (S_0 + ... + S_{owner-1}) + S_owner: the same bits as adding the threads' sums in thread order, whatever the
    // scheduling. A shared partner's force then crosses the cores once a step (buffer to owner) instead of twice
    // (the owner's cleared line to the writer and back), and every thread but the last writes its own rows in place.
    const std::size_t row_begin = nlist_.thread_rows[static_cast<std::size_t>(tid)];
    const std::size_t row_end = nlist_.thread_rows[static_cast<std::size_t>(tid) + 1];
    Vec3* F = p_.f.data();
    Vec3* T = p_.t.data();
    Vec3* Fx = F;  // partners j >= row_end
    Vec3* Tx = T;
    if (nt > 1) {
      // Only rows [row_end, thread_hi[tid]) of the buffer are written; the rest is neither cleared nor read.
      const std::size_t hi = nlist_.thread_hi[static_cast<std::size_t>(tid)];
      if (hi > row_end) {
        thread_f_[tid].resize(n);
        thread_t_[tid].resize(n);
        std::fill(thread_f_[tid].begin() + row_end, thread_f_[tid].begin() + hi, Vec3::Zero());
        std::fill(thread_t_[tid].begin() + row_end, thread_t_[tid].begin() + hi, Vec3::Zero());
        Fx = thread_f_[tid].data();
        Tx = thread_t_[tid].data();
      }
    }
    if (!drift) {  // the drift clears them otherwise
      std::fill(p_.f.begin() + row_begin, p_.f.begin() + row_end, Vec3::Zero());
      std::fill(p_.t.begin() + row_begin, p_.t.begin() + row_end, Vec3::Zero());
    }
    std::fill(thread_wall_f_[tid].begin(), thread_wall_f_[tid].end(), Vec3::Zero());
    // No barrier here: until the one after the pair loop each thread writes only its own rows' forces, its own
    // buffers and history entries, and reads what no thread writes.
    if (use_batch) {
      // The batch kernel (contact_batch.hpp): touching entries are gathered in list order, evaluated a batch at
      // a time, and their forces added in list order, so every sum is formed as in the scalar loop below.
      contact::ContactBatch& B = thread_batch_[static_cast<std::size_t>(tid)];
      std::int32_t bi[contact::kBatch], bj[contact::kBatch];
      std::int64_t bk[contact::kBatch];
      std::size_t count = 0;
      auto flush = [&]() {
        contact::evaluate_contact_batch(R, Coh::kId, pc, B, count, dt, reduce);
        for (std::size_t c = 0; c < count; ++c) {
          const auto i = static_cast<std::size_t>(bi[c]), j = static_cast<std::size_t>(bj[c]);
          ContactHistory& h = nlist_.history[static_cast<std::size_t>(bk[c])];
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
      const PosRadius* xr = xr_.data();
      // The arrays through local pointers and the row's own values in locals: the stores to `live` (a char, which
      // may alias anything) would otherwise make the compiler reload every array pointer and the row's values for
      // each entry. Nothing here is written by flush() (forces, torques and histories only).
      const std::int64_t* off = nlist_.offsets.data();
      const std::int32_t* nbr = nlist_.neighbors.data();
      unsigned char* live_of = nlist_.live.data();
      ContactHistory* hist = nlist_.history.data();
      const PairMotion* vm = vm_.data();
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
    } else
    for (std::size_t i = row_begin; i < row_end; ++i) {
      const Vec3 xi = packed_position(i);
      const double ri = p_.radius[i];
      for (auto k = nlist_.offsets[i]; k < nlist_.offsets[i + 1]; ++k) {
        const auto j = static_cast<std::size_t>(nlist_.neighbors[static_cast<std::size_t>(k)]);
        const Vec3 dx = xi - packed_position(j);
        const double rj = p_.radius[j];
        const double rsum = ri + rj;
        const double dist2 = dx.squaredNorm();
        ContactHistory& h = nlist_.history[static_cast<std::size_t>(k)];
        if (dist2 >= rsum * rsum) {
          if constexpr (kBeyondContact) {
            double& state = nlist_.state[static_cast<std::size_t>(k)];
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
            double& state = nlist_.state[static_cast<std::size_t>(k)];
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
        geo.m_eff = contact::effective_mass(p_.mass[i], p_.mass[j]);
        geo.lever_i = ri - 0.5 * geo.delta;
        geo.lever_j = rj - 0.5 * geo.delta;
        geo.cohesion_area = Coh::pair_area(dist, ri, rj, geo.delta, geo.r_eff);
        if constexpr (R == RollingModel::kEpsd)
          geo.rolling_inertia = contact::rolling_inertia(p_.mass[i], ri, p_.mass[j], rj);
        const ContactMotion mo{packed_velocity(i) - packed_velocity(j), packed_omega(i), packed_omega(j)};
        double no_state = 0.0;
        double& coh_state = Coh::kState ? nlist_.state[static_cast<std::size_t>(k)] : no_state;
        const auto res = contact::evaluate_contact_model<R, Coh>(pc, geo, mo, h, coh_state, dt, reduce);
        if constexpr (kBeyondContact) {
          const double fc = Bridge::force(cap, nlist_.state[static_cast<std::size_t>(k)], -geo.delta, ri, rj);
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
    barrier_.wait(tid);
    // Per particle: the other threads' partial sums, then the walls, then (in the call's last step) the second half
    // kick.
    auto reduce_threads = [&](std::size_t i) {
      // The lower threads' buffers in thread order, then this thread's own sum (see the pair loop). Starting the sum
      // at +0 changes no bits: a buffer's sums start at +0 too, so they are never -0.
      Vec3 f_low = Vec3::Zero(), t_low = Vec3::Zero();
      bool any = false;
      for (int t = 0; t < tid; ++t) {
        const auto u = static_cast<std::size_t>(t);
        if (i < nlist_.thread_rows[u + 1] || i >= nlist_.thread_hi[u]) continue;
        f_low += thread_f_[t][i];
        t_low += thread_t_[t][i];
        any = true;
      }
      if (any) {
        p_.f[i] = f_low + p_.f[i];
        p_.t[i] = t_low + p_.t[i];
      }
    };
    if (use_wall_batch) {
      // The rows of this thread (the same as in the scalar branch below, so the per-thread wall sums are the
      // same); the wall contacts go through the batch kernel, gathered and added in particle and candidate order.
      const std::size_t t_id = static_cast<std::size_t>(tid), lo = own_lo, hi = own_hi;
      contact::ContactBatch& B = thread_batch_[t_id];
      std::int32_t bi[contact::kBatch], bw[contact::kBatch];
      ContactHistory* bh[contact::kBatch];
      std::size_t count = 0, kicked = lo;
      std::vector<Vec3>& wall_f = thread_wall_f_[t_id];
      auto flush = [&]() {
        contact::evaluate_contact_batch(R, WallCoh::kId, pc, B, count, dt, reduce, true);
        for (std::size_t c = 0; c < count; ++c) {
          const auto i = static_cast<std::size_t>(bi[c]);
          bh[c]->shear = Vec3(B.sx[c], B.sy[c], B.sz[c]);
          if constexpr (R == RollingModel::kEpsd2) bh[c]->rolling = Vec3(B.rx[c], B.ry[c], B.rz[c]);
          const Vec3 f(B.fx[c], B.fy[c], B.fz[c]);
          p_.f[i] += f;
          p_.t[i] += Vec3(B.tix[c], B.tiy[c], B.tiz[c]);
          wall_f[static_cast<std::size_t>(bw[c])] -= f;
          max_ov = std::max(max_ov, B.ov[c]);
        }
        count = 0;
      };
      const auto& walls = setup_.walls;
      for (std::size_t i = lo; i < hi; ++i) {
        reduce_threads(i);
        const double r = p_.radius[i];
        WallSlots& slots = p_.wall_contacts[i];
        for (auto cw = wall_offsets_[i]; cw < wall_offsets_[i + 1]; ++cw) {
          // The same contact test and slot bookkeeping as wall_forces_impl; then the contact goes into the batch.
          const auto wi = static_cast<std::size_t>(wall_candidates_[static_cast<std::size_t>(cw)]);
          const RectWall& w = walls[wi];
          const int wid = static_cast<int>(wi);
          Vec3 d;
          double dist2 = 0;
          const int slot = wall_contact_slot(i, wi, d, dist2);
          if (slot < 0) continue;
          const contact::PairConstants& wc = setup_.wall_materials[static_cast<std::size_t>(w.material)];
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
          B.mi[c] = p_.mass[i];
          const PairMotion& mo = vm_[i];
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
    } else {
      for (std::size_t i = own_lo; i < own_hi; ++i) {
        reduce_threads(i);
        if (wall_offsets_[i + 1] > wall_offsets_[i]) wall_forces_impl<R, WallCoh>(i, tid, p_.f[i], p_.t[i], max_ov);
        if (kick_now) kick_half(i);
      }
    }
    ov_slot[static_cast<std::size_t>(tid)].v[step & 1] = max_ov;
    if (tid == 0) completed = step + 1;
    }  // steps
    for (std::size_t i = own_lo; i < own_hi; ++i) {
      p_.x[i] = packed_position(i);
      p_.v[i] = packed_velocity(i);
      p_.w[i] = packed_omega(i);
    }
  };
  barrier_.reset(nt);
  if (nt == 1 && !omp_in_parallel()) {
    per_thread();
  } else {
#pragma omp parallel num_threads(nt)
    per_thread();
  }
  drift_pending_ = stopped_after_drift;
  rebuild_pending_ = stopped_after_drift && need_rebuild != 0;
  overlap_step_in_call_ = -1;
  if (completed == 0) return 0;
  // The last completed step's wall forces and overlap (a step stopped after its drift has touched neither).
  for (std::size_t w = 0; w < wall_force_.size(); ++w) {
    Vec3 s = Vec3::Zero();
    for (int t = 0; t < nt; ++t) s += thread_wall_f_[t][w];
    wall_force_[w] = s;
  }
  double last = 0.0;
  for (const auto& slot : ov_slot) last = std::max(last, slot.v[(completed - 1) & 1]);
  max_overlap_fraction_ = last;
  if (violation_step < 0 && last > overlap_limit) {
    violation_step = completed - 1;
    violation_ov = last;
  }
  overlap_step_in_call_ = violation_step;
  overlap_in_call_ = violation_ov;
  return completed;
}

double Simulation::kinetic_energy_translational() const {
  double e = 0;
  for (std::size_t i = 0; i < p_.size(); ++i) e += 0.5 * p_.mass[i] * p_.v[i].squaredNorm();
  return e;
}

double Simulation::kinetic_energy_rotational() const {
  double e = 0;
  for (std::size_t i = 0; i < p_.size(); ++i) e += 0.5 * p_.w[i].squaredNorm() / p_.inv_inertia[i];
  return e;
}

double Simulation::potential_energy() const {
  double e = 0;
  for (std::size_t i = 0; i < p_.size(); ++i) e -= p_.mass[i] * setup_.gravity.dot(p_.x[i]);
  return e;
}

std::int64_t Simulation::pairs_with_memory() const {
  std::int64_t n = 0;
  for (const auto& h : nlist_.history) n += h.nonzero() ? 1 : 0;
  return n;
}

double Simulation::total_mass() const {
  double m = 0;
  for (double x : p_.mass) m += x;
  return m;
}

double Simulation::elastic_energy() const {
  double e = 0;
  const auto& pc = setup_.particle_pair;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    for (auto k = nlist_.offsets[i]; k < nlist_.offsets[i + 1]; ++k) {
      const auto j = static_cast<std::size_t>(nlist_.neighbors[static_cast<std::size_t>(k)]);
      const double dist = (p_.x[i] - p_.x[j]).norm();
      const double delta = p_.radius[i] + p_.radius[j] - dist;
      if (delta <= 0) continue;
      const double r_eff = contact::effective_radius(p_.radius[i], p_.radius[j]);
      e += contact::hertz_energy(pc.e_star, r_eff, delta);
      const double kt = contact::tangential_stiffness(pc.g_star, r_eff, delta);
      e += 0.5 * kt * nlist_.history[static_cast<std::size_t>(k)].shear.squaredNorm();
    }
    for (const auto& w : setup_.walls) {
      if (!w.active) continue;
      const double dist = (p_.x[i] - w.closest_point(p_.x[i])).norm();
      const double delta = p_.radius[i] - dist;
      if (delta > 0) e += contact::hertz_energy(setup_.wall_materials[static_cast<std::size_t>(w.material)].e_star,
                                                p_.radius[i], delta);
    }
  }
  return e;
}

void Simulation::check_finite() const {
  for (std::size_t i = 0; i < p_.size(); ++i) {
    if (!p_.x[i].allFinite() || !p_.v[i].allFinite() || !p_.w[i].allFinite()) {
      std::ostringstream os;
      os << "particle " << p_.id[i] << " has a non-finite position or velocity at t = " << time_s_ << " s";
      throw PhysicsError(os.str());
    }
  }
}

void Simulation::save_state(std::ostream& out) const {
  io::BinaryWriter w(out);
  w.put(time_s_);
  w.put(steps_);
  w.put(rebuilds_);
  w.put(max_overlap_fraction_);
  w.vec(p_.id);
  w.vec(p_.x);
  w.vec(p_.v);
  w.vec(p_.w);
  w.vec(p_.f);
  w.vec(p_.t);
  w.vec(p_.radius);
  w.vec(p_.mass);
  w.vec(p_.inv_mass);
  w.vec(p_.inv_inertia);
  w.vec(p_.wall_contacts);
  w.vec(nlist_.offsets);
  w.vec(nlist_.neighbors);
  w.vec(nlist_.history);
  w.vec(nlist_.state);  // empty unless a chosen model keeps per-contact state
  w.vec(nlist_.thread_rows);
  w.vec(x_ref_);
  w.vec(wall_force_);
  std::vector<char> active;
  for (const auto& wall : setup_.walls) active.push_back(wall.active ? 1 : 0);
  w.vec(active);
}

void Simulation::load_state(std::istream& in) {
  choose_models();  // model_state_, before the state's sizes are checked
  io::BinaryReader r(in);
  r.get(time_s_);
  r.get(steps_);
  r.get(rebuilds_);
  r.get(max_overlap_fraction_);
  r.vec(p_.id);
  r.vec(p_.x);
  r.vec(p_.v);
  r.vec(p_.w);
  r.vec(p_.f);
  r.vec(p_.t);
  r.vec(p_.radius);
  r.vec(p_.mass);
  r.vec(p_.inv_mass);
  r.vec(p_.inv_inertia);
  r.vec(p_.wall_contacts);
  r.vec(nlist_.offsets);
  r.vec(nlist_.neighbors);
  r.vec(nlist_.history);
  r.vec(nlist_.state);
  r.vec(nlist_.thread_rows);
  r.vec(x_ref_);
  r.vec(wall_force_);
  std::vector<char> active;
  r.vec(active);
  if (active.size() != setup_.walls.size() || nlist_.thread_rows.size() != static_cast<std::size_t>(setup_.threads) + 1)
    throw IoError("checkpoint does not match this case (walls or thread count differ)");
  if (model_state_ ? nlist_.state.size() != nlist_.neighbors.size() : !nlist_.state.empty())
    throw IoError("checkpoint does not match this case (a cohesion model with per-contact state in one, not in the "
                  "other)");
  // A checkpoint that passed its checksum but does not hold together (a bug, or a hand-made file) is refused here
  // rather than read out of bounds later.
  const std::size_t n = p_.id.size();
  const bool sizes_ok = p_.x.size() == n && p_.v.size() == n && p_.w.size() == n && p_.f.size() == n &&
                        p_.t.size() == n && p_.radius.size() == n && p_.mass.size() == n && p_.inv_mass.size() == n &&
                        p_.inv_inertia.size() == n && p_.wall_contacts.size() == n && x_ref_.size() == n &&
                        wall_force_.size() == setup_.walls.size() && nlist_.offsets.size() == n + 1 &&
                        nlist_.history.size() == nlist_.neighbors.size();
  if (!sizes_ok) throw IoError("checkpoint is corrupt (particle or neighbour arrays of inconsistent sizes)");
  if (nlist_.offsets.front() != 0 || nlist_.offsets.back() != static_cast<std::int64_t>(nlist_.neighbors.size()))
    throw IoError("checkpoint is corrupt (neighbour list offsets)");
  for (std::size_t i = 0; i < n; ++i) {
    if (nlist_.offsets[i + 1] < nlist_.offsets[i]) throw IoError("checkpoint is corrupt (neighbour list offsets)");
    for (std::int64_t k = nlist_.offsets[i]; k < nlist_.offsets[i + 1]; ++k) {
      const std::int32_t j = nlist_.neighbors[static_cast<std::size_t>(k)];
      if (j <= static_cast<std::int64_t>(i) || j >= static_cast<std::int64_t>(n))
        throw IoError("checkpoint is corrupt (neighbour index out of range)");
    }
    if (!(p_.radius[i] > 0) || !std::isfinite(p_.radius[i]) || !p_.x[i].allFinite() || !(p_.mass[i] > 0))
      throw IoError("checkpoint is corrupt (particle " + std::to_string(i) + ": radius, mass or position)");
    for (const auto& slot : p_.wall_contacts[i])
      if (slot.wall < -1 || slot.wall >= static_cast<int>(setup_.walls.size()))
        throw IoError("checkpoint is corrupt (wall contact names no wall)");
  }
  for (std::size_t k = 0; k < nlist_.thread_rows.size(); ++k)
    if (nlist_.thread_rows[k] > n || (k > 0 && nlist_.thread_rows[k] < nlist_.thread_rows[k - 1]))
      throw IoError("checkpoint is corrupt (thread rows)");
  if (!std::isfinite(time_s_) || steps_ < 0) throw IoError("checkpoint is corrupt (time or step count)");
  for (std::size_t k = 0; k < active.size(); ++k) setup_.walls[k].active = active[k] != 0;
  nlist_.set_thread_extents();
  nlist_.set_live();
}

}  // namespace dd
