#pragma once
/// The DEM integrator: velocity Verlet, cell-sorted half neighbour list with contact history, OpenMP forces
/// with per-thread buffers (no atomics), walls. Deterministic for a given setup and thread count.
#include <cstdint>
#include <iosfwd>
#include <vector>

#include "solver/case/case_config.hpp"
#include "solver/contact/contact_batch.hpp"
#include "solver/contact/effective_properties.hpp"
#include "solver/geometry/wall.hpp"
#include "solver/sim/neighbor_list.hpp"
#include "solver/sim/particles.hpp"
#include "solver/sim/team_barrier.hpp"

namespace dd {

/// The Verlet skin a Simulation takes when SimulationSetup::skin_m is 0 (and the LIGGGHTS export writes, so both
/// solvers list the same pairs and rebuild on the same criterion).
inline double default_verlet_skin_m(double min_radius_m) { return 0.5 * min_radius_m; }

struct SimulationSetup {
  contact::PairConstants particle_pair;               ///< particle-particle
  std::vector<contact::PairConstants> wall_materials; ///< particle-wall, indexed by RectWall::material
  RollingModel rolling = RollingModel::kNone;
  CohesionModel cohesion = CohesionModel::kNone;
  bool cohesion_reduces_limits = false;
  /// A separated pair keeps its tangential spring until the next neighbour-list rebuild (LIGGGHTS 3.8); false:
  /// forgotten at separation. The rolling spring is forgotten at separation either way.
  bool shear_memory_until_rebuild = false;
  /// Capillary liquid bridges between particles (candidate extension; off by default, no wall bridges).
  contact::CapillaryConstants capillary;
  Vec3 gravity = Vec3(0, 0, -9.81);  ///< m/s^2
  double dt_s = 1e-6;
  double skin_m = 0.0;               ///< Verlet skin; 0: default_verlet_skin_m(smallest radius)
  DomainBox domain;
  std::vector<RectWall> walls;
  int threads = 1;
};

class Simulation {
 public:
  Simulation(SimulationSetup setup, Particles particles);
  /// Restores a simulation saved by save_state() with the same setup (checkpoint resume).
  static Simulation from_state(SimulationSetup setup, std::istream& in);

  /// Advances one time step.
  void step();
  /// Advances n steps, the same bit for bit as n calls of step(), holding one OpenMP region over the steps between
  /// rebuilds. Stops early, at most one step after the first step whose largest overlap / radius exceeds
  /// `overlap_limit`, and reports that step in overlap_step(). Returns the steps advanced.
  std::int64_t run_steps(std::int64_t n, double overlap_limit = kNoOverlapLimit);
  static constexpr double kNoOverlapLimit = 1e300;
  /// The step count after the step that exceeded run_steps()'s overlap limit in its last call, or -1; with its time
  /// and overlap / radius.
  std::int64_t overlap_step() const { return overlap_step_; }
  double overlap_time_s() const { return overlap_time_s_; }
  double overlap_fraction() const { return overlap_fraction_; }

  double time_s() const { return time_s_; }
  std::int64_t step_count() const { return steps_; }
  double dt_s() const { return setup_.dt_s; }
  const SimulationSetup& setup() const { return setup_; }
  const Particles& particles() const { return p_; }
  /// Mutable access for tests and setup; call refresh() after changing positions.
  Particles& particles_mut() { return p_; }
  /// Rebuilds the neighbour list and recomputes forces (after external changes of the state).
  void refresh();

  void set_wall_active(int wall, bool active);
  /// Every particle-wall contact forgets its springs (the contacts themselves are found again next step).
  void clear_wall_memory();
  const std::vector<RectWall>& walls() const { return setup_.walls; }

  /// Sum of the forces the particles exert on each wall in the last force evaluation, N.
  const std::vector<Vec3>& wall_forces() const { return wall_force_; }
  /// Largest overlap / smaller radius of the last force evaluation.
  double max_overlap_fraction() const { return max_overlap_fraction_; }
  std::int64_t rebuild_count() const { return rebuilds_; }
  /// Particle pairs whose contact memory (tangential or rolling spring) is not zero, touching or not.
  std::int64_t pairs_with_memory() const;
  std::size_t pair_count() const { return nlist_.neighbors.size(); }

  double kinetic_energy_translational() const;
  double kinetic_energy_rotational() const;
  /// Gravitational potential energy relative to the origin, J.
  double potential_energy() const;
  /// Elastic energy in normal and tangential springs of all contacts, J (Hertz 8/15 E* sqrt(R*) d^2.5).
  double elastic_energy() const;
  double total_mass() const;

  /// Throws PhysicsError when a position or velocity is not finite.
  void check_finite() const;

  /// Binary state for checkpoints (the setup is rebuilt from the case).
  void save_state(std::ostream& out) const;
  void load_state(std::istream& in);

 private:
  struct NoRefresh {};
  Simulation(SimulationSetup setup, Particles particles, NoRefresh);
  void init();
  double choose_models();
  void rebuild();
  /// `set_ref`: also x_ref_ = x (a rebuild); a restored checkpoint keeps its x_ref_. Sizes xr_ and vm_.
  void build_wall_candidates(bool set_ref);
  /// The forces of the current state, without kick or drift.
  void compute_forces();
  /// Up to `steps` steps in one parallel region: `drift`, a step's first half kick and drift; then the forces;
  /// `kick`, its second half kick (v += (F/m + g) dt/2, w += T/I dt/2), per particle. Several steps need both.
  /// Stops after the drift of a step that needs a rebuild, or that follows a step whose overlap exceeded
  /// `overlap_limit` (drift_pending_ set; rebuild_pending_ when a rebuild is due). Returns the completed steps.
  std::int64_t advance(bool kick, bool drift, std::int64_t steps, double overlap_limit);
  /// One call of advance(), stage by stage (sim/time_step.cpp). `Coh`, `Bridge`: models of
  /// contact/cohesion_registry.hpp (the wall contacts use Coh::Wall).
  template <RollingModel R, class Coh, class Bridge>
  class TimeStep;
  template <RollingModel R, class WallCoh>
  void wall_forces_impl(std::size_t i, int thread, Vec3& f, Vec3& t, double& max_ov);
  int wall_contact_slot(std::size_t i, std::size_t wi, Vec3& d, double& dist2);

  SimulationSetup setup_;
  Particles p_;
  NeighborList nlist_;
  NeighborScratch nscratch_;
  double cell_size_m_ = 1.0;
  /// Pair list cutoff beyond R_i + R_j: the skin, or the reach of a bridge model if that is larger.
  double pair_reach_m_ = 0.0;
  bool model_state_ = false;  ///< a chosen cohesion or bridge model keeps per-pair state (NeighborList::state)
  std::vector<Vec3> x_ref_;  ///< positions at the last rebuild
  /// Position and radius packed per particle (one 32-byte load per partner in the pair walk instead of two
  /// arrays). Within advance() this and vm_ hold the particles' position and velocities: copied from the particle
  /// arrays at its start, integrated by the drift and the kicks, copied back at its end.
  struct alignas(32) PosRadius {
    double x, y, z, r;
  };
  std::vector<PosRadius> xr_;
  PosRadius packed(std::size_t i) const { return {p_.x[i].x(), p_.x[i].y(), p_.x[i].z(), p_.radius[i]}; }
  /// Velocity, mass and angular velocity packed per particle, one 64-byte line: what the pair walk reads of a
  /// touching partner (three arrays and up to five cache lines before; the partner's loads were its largest cost).
  /// Written with xr_. The last slot holds the inverse moment of inertia for the kicks, which read the line anyway.
  struct alignas(64) PairMotion {
    double vx, vy, vz, m, wx, wy, wz, inv_inertia;
  };
  std::vector<PairMotion> vm_;
  PairMotion packed_motion(std::size_t i) const {
    const Vec3& v = p_.v[i];
    const Vec3& w = p_.w[i];
    return {v.x(), v.y(), v.z(), p_.mass[i], w.x(), w.y(), w.z(), p_.inv_inertia[i]};
  }
  Vec3 packed_position(std::size_t i) const { return {xr_[i].x, xr_[i].y, xr_[i].z}; }
  Vec3 packed_velocity(std::size_t i) const { return {vm_[i].vx, vm_[i].vy, vm_[i].vz}; }
  Vec3 packed_omega(std::size_t i) const { return {vm_[i].wx, vm_[i].wy, vm_[i].wz}; }
  /// Walls within radius + skin of each particle at the last rebuild (CSR); only these are checked each step.
  std::vector<std::int32_t> wall_offsets_, wall_candidates_;
  std::vector<std::vector<std::int32_t>> wall_part_;  ///< per-thread parts of wall_candidates_ (kept storage)
  std::vector<std::vector<Vec3>> thread_f_, thread_t_;
  std::vector<contact::ContactBatch> thread_batch_;  ///< scratch of the batched pair loop, one per thread
  /// Per thread, padded apart: the largest overlap / radius of its contacts in a step, two steps at a time (a step
  /// fills its own while the threads still read the previous one's).
  struct alignas(64) OverlapSlot {
    double v[2];
  };
  std::vector<OverlapSlot> thread_overlap_;
  TeamBarrier barrier_;  ///< the barriers of a step inside TimeStep's region
  std::vector<std::vector<Vec3>> thread_wall_f_;
  std::vector<Vec3> wall_force_;
  double time_s_ = 0.0;
  std::int64_t steps_ = 0;
  std::int64_t rebuilds_ = 0;
  double max_overlap_fraction_ = 0.0;
  bool drift_pending_ = false, rebuild_pending_ = false;
  std::int64_t overlap_step_in_call_ = -1;  ///< index within advance()'s steps of an overlap above the limit
  double overlap_in_call_ = 0.0;            ///< and that overlap / radius
  std::int64_t overlap_step_ = -1;
  double overlap_time_s_ = 0.0, overlap_fraction_ = 0.0;
  double max_radius_ = 0.0;
};

}  // namespace dd
