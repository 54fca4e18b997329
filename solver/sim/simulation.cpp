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
