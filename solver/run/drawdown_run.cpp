#include "solver/run/drawdown_run.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "solver/core/errors.hpp"
#include "solver/io/binary_stream.hpp"
#include "solver/io/run_file.hpp"
#include "solver/io/safe_file.hpp"
#include "solver/run/fill_compaction.hpp"
#include "solver/run/setup.hpp"
#include "solver/sim/insertion.hpp"

namespace dd {
namespace {

constexpr char kCheckpointMagic[9] = "DDCKPT03";
constexpr char kCheckpointMagicV2[9] = "DDCKPT02";  ///< read too: the format before the checksum

/// Driver bookkeeping that a checkpoint must carry besides the particle state.
struct DriverState {
  std::int32_t phase = 0;  ///< 0 settling, 1 flowing
  std::int32_t settled = 0;
  double t_open = 0.0;
  double next_sample_t = 0.0;
  std::int64_t next_snapshot = 0;
  double next_checkpoint_t = 0.0;
  double mass_initial = 0.0;
  double fill_top = 0.0;
  double max_rot_ke_settle = 0.0;
  double settled_bed_height = 0.0;
  double quiet_since_t = -1.0;   ///< since when the stop's quiet conditions hold (-1: they do not)
  double quiet_since_mass = 0.0; ///< upper box mass then, kg
  double compaction_time_s = -1.0;    ///< fill.compaction's simulated time before t = 0 (-1: none)
  std::int64_t compaction_steps = 0;
  std::int32_t compaction_calm = 0;   ///< its kinetic-energy criterion held
};

void save_snapshot(io::BinaryWriter& w, const Snapshot& s) {
  w.str(s.label);
  w.put(s.time_s);
  w.vec(s.id);
  w.vec(s.x);
  w.vec(s.v);
  w.vec(s.w);
  w.vec(s.radius);
}

Snapshot load_snapshot(io::BinaryReader& r) {
  Snapshot s;
  r.str(s.label);
  r.get(s.time_s);
  r.vec(s.id);
  r.vec(s.x);
  r.vec(s.v);
  r.vec(s.w);
  r.vec(s.radius);
  return s;
}

std::string format_eta(double s) {
  char buf[32];
  if (!std::isfinite(s) || s < 0) return "--";
  if (s >= 3600) std::snprintf(buf, sizeof buf, "%dh%02dm", static_cast<int>(s / 3600), static_cast<int>(s / 60) % 60);
  else if (s >= 60) std::snprintf(buf, sizeof buf, "%dm%02ds", static_cast<int>(s / 60), static_cast<int>(s) % 60);
  else std::snprintf(buf, sizeof buf, "%.0fs", s);
  return buf;
}

class Runner {
 public:
  Runner(const CaseConfig& c, const RunOptions& o) : c_(c), o_(o), ts_(choose_time_step(c)) {
    snap_times_ = c.output.snapshot_times_s;
    std::sort(snap_times_.begin(), snap_times_.end());
  }

  RunResult run() {
    check_cohesion_stability(c_);
    const auto wall_start = std::chrono::steady_clock::now();
    wall_start_ = wall_start;
    bool resumed = false;
    if (o_.resume && !o_.out_path.empty() && std::filesystem::exists(checkpoint_path())) {
      load_checkpoint();
      resumed = true;
      res_.resumed_from_time_s = sim_->time_s();
      for (const auto& s : res_.snapshots)  // its wall time was an earlier start's, not kept
        if (s.label == "discharge_ended") res_.discharge_ended_time_s = s.time_s;
    } else {
      start_fresh();
    }
    last_progress_ = std::chrono::steady_clock::now();
    const auto loop_start = last_progress_;
    progress_start_sim_t_ = sim_->time_s();
    progress_start_ = last_progress_;
    bool skip_bookkeeping = resumed;  // the checkpoint was written after this iteration's bookkeeping
    for (;;) {
      if (!skip_bookkeeping) {
        if (bookkeeping()) break;
        if (c_.output.checkpoint_interval_s > 0 && sim_->time_s() >= st_.next_checkpoint_t && !o_.out_path.empty()) {
          st_.next_checkpoint_t += c_.output.checkpoint_interval_s;
          write_checkpoint();
        }
        if (o_.stop_requested && o_.stop_requested->load()) {
          if (!o_.out_path.empty()) write_checkpoint();
          throw Interrupted("stopped at t = " + std::to_string(sim_->time_s()) + " s; checkpoint " + checkpoint_path() +
                            " written, continue with --resume");
        }
      }
      skip_bookkeeping = false;
      // The steps up to the next one where bookkeeping may act, in one go (one OpenMP region between rebuilds).
      sim_->run_steps(steps_to_next_event(), c_.guards.max_overlap_fraction);
      if (sim_->overlap_step() >= 0) overlap_error();
      if (o_.halt_after_steps >= 0 && sim_->step_count() >= o_.halt_after_steps) std::_Exit(137);
      if (o_.progress) progress();
    }
    res_.loop_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - loop_start).count();
    if (o_.progress) std::fprintf(stderr, "\n");
    finish_result(std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count());
    if (!o_.out_path.empty()) {
      io::write_run_file(o_.out_path, c_, res_);
      if (!vtk_files_.empty()) io::write_pvd(vtk_dir() + "/series.pvd", vtk_files_, vtk_times_);
      std::error_code ec;
      std::filesystem::remove(checkpoint_path(), ec);
    }
    return res_;
  }

 private:
  std::string checkpoint_path() const { return o_.out_path + ".ckpt"; }
  std::string vtk_dir() const { return o_.out_path + ".vtk"; }

  void start_fresh() {
    Particles particles;
    if (!c_.fill.packing_file.empty()) {
      auto pk = io::read_packing(c_.fill.packing_file, c_);
      particles = std::move(pk.particles);
      st_.fill_top = pk.fill_top_z_m;
    } else {
      auto ins = insert_upper_box(c_, particle_count_for_fill(c_));
      particles = std::move(ins.particles);
      st_.fill_top = ins.top_z_m;
    }
    walls_ = apparatus_walls(c_, st_.fill_top);
    if (compaction_requested(c_.fill.compaction)) {
      if (o_.progress)
        std::fprintf(stderr, "dem-run: compacting the fill without cohesion, friction x %g\n",
                     c_.fill.compaction_friction_factor);
      CompactionResult packed = compact_fill(c_, particles, walls_, ts_, o_.threads, o_.progress);
      particles = std::move(packed.particles);
      st_.compaction_time_s = packed.time_s;
      st_.compaction_steps = packed.steps;
      st_.compaction_calm = packed.calm ? 1 : 0;
    }
    sim_ = std::make_unique<Simulation>(make_setup(c_, walls_, ts_, o_.threads), std::move(particles));
    st_.next_checkpoint_t = c_.output.checkpoint_interval_s;
  }

  double settle_min_time() const { return c_.fill.packing_file.empty() ? c_.fill.settle_min_time_s : 0.0; }

  /// How many steps (>= 1) may run before bookkeeping() or the loop's own checks can act again: at the next check
  /// step, when the time reaches one of bookkeeping's thresholds, or at --halt-after-steps. The time is accumulated
  /// as Simulation does it, step by step, so the steps run in one go end where the step-by-step loop would act.
  std::int64_t steps_to_next_event() const {
    const std::int64_t step = sim_->step_count();
    const std::int64_t interval = c_.guards.check_interval_steps;
    std::int64_t limit = interval - step % interval;
    if (o_.halt_after_steps >= 0) limit = std::max<std::int64_t>(1, std::min(limit, o_.halt_after_steps - step));
    double next = st_.next_sample_t;  // t >= min(a, b) exactly when t >= a or t >= b
    if (c_.output.checkpoint_interval_s > 0 && !o_.out_path.empty()) next = std::min(next, st_.next_checkpoint_t);
    if (st_.phase == 1) {
      next = std::min(next, st_.t_open + c_.time.flow_time_s - 0.5 * sim_->dt_s());
      if (st_.next_snapshot < static_cast<std::int64_t>(snap_times_.size()))
        next = std::min(next, st_.t_open + snap_times_[static_cast<std::size_t>(st_.next_snapshot)]);
    }
    double t = sim_->time_s();
    for (std::int64_t k = 1; k < limit; ++k) {
      t += sim_->dt_s();
      if (t >= next) return k;
    }
    return limit;
  }

  /// Phase changes, load-cell samples and snapshots at the current state. Returns true when the run is over.
  bool bookkeeping() {
    const double t = sim_->time_s();
    const bool check_step = sim_->step_count() % c_.guards.check_interval_steps == 0;
    if (check_step) sim_->check_finite();
    if (st_.phase == 0) {
      if (check_step) {
        const double ke = sim_->kinetic_energy_translational() + sim_->kinetic_energy_rotational();
        st_.max_rot_ke_settle = std::max(st_.max_rot_ke_settle, sim_->kinetic_energy_rotational());
        const bool calm = ke / sim_->total_mass() < c_.fill.settle_ke_per_mass_j_kg && t >= settle_min_time();
        if (calm || t >= c_.fill.settle_max_time_s) open_flaps(calm);
      }
    } else if (t >= st_.t_open + c_.time.flow_time_s - 0.5 * sim_->dt_s()) {
      sample_loadcell();
      take_snapshot("end");
      res_.stop_reason = "flow_time";
      return true;
    }
    if (t >= st_.next_sample_t) {
      sample_loadcell();
      st_.next_sample_t += c_.output.loadcell_interval_s;
      if (st_.phase == 1 && watch_discharge() && discharge_ended(t)) {
        res_.discharge_ended_time_s = t;
        res_.discharge_ended_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start_).count();
        if (c_.stop.when_discharged) {
          take_snapshot("end");
          res_.stop_reason = "discharge_ended";
          return true;
        }
        take_snapshot("discharge_ended");
      }
    }
    while (st_.phase == 1 && st_.next_snapshot < static_cast<std::int64_t>(snap_times_.size()) &&
           t >= st_.t_open + snap_times_[static_cast<std::size_t>(st_.next_snapshot)]) {
      char label[48];
      std::snprintf(label, sizeof label, "t_after_opening=%.4g", snap_times_[static_cast<std::size_t>(st_.next_snapshot)]);
      take_snapshot(label);
      ++st_.next_snapshot;
    }
    return false;
  }

  /// Whether this sample evaluates the stop criterion: always when it ends the run; with
  /// snapshot_when_discharged only until it first holds (its snapshot, kept in the checkpoint, says so).
  bool watch_discharge() const {
    if (c_.stop.when_discharged) return true;
    if (!c_.stop.snapshot_when_discharged) return false;
    for (const auto& s : res_.snapshots)
      if (s.label == "discharge_ended") return false;
    return true;
  }

  /// The stop criterion at a load-cell sample (docs/case-file.md, "End of the run"): the particles' translational
  /// kinetic energy per mass has stayed below stop.ke_per_mass_j_kg at every sample for stop.hold_time_s, and the
  /// upper box lost less than stop.mass_rate_fraction_per_s of its initial mass per second over that time. A window
  /// whose mass rate is too high starts again from this sample.
  bool discharge_ended(double t) {
    const auto& sp = c_.stop;
    // Translational only: no rolling model resists spin about a contact normal, so a few particles lying alone or
    // caged can spin for ever without moving (small.toml arched: 2e-4 J/kg of rotation from one at 237 rad/s).
    const double ke = sim_->kinetic_energy_translational() / sim_->total_mass();
    const double m = res_.loadcell.mass_upper_kg.back();
    if (ke >= sp.ke_per_mass_j_kg) {
      st_.quiet_since_t = -1.0;
      return false;
    }
    if (st_.quiet_since_t < 0) {
      st_.quiet_since_t = t;
      st_.quiet_since_mass = m;
      return false;
    }
    const double held = t - st_.quiet_since_t;
    if (held < sp.hold_time_s) return false;
    if ((st_.quiet_since_mass - m) / held < sp.mass_rate_fraction_per_s * st_.mass_initial) return true;
    st_.quiet_since_t = t;
    st_.quiet_since_mass = m;
    return false;
  }

  void open_flaps(bool calm) {
    st_.phase = 1;
    st_.settled = calm ? 1 : 0;
    st_.t_open = sim_->time_s();
    st_.mass_initial = mass_upper();
    st_.settled_bed_height = bed_height();
    take_snapshot("settled");
    if (!o_.save_packing_path.empty()) io::write_packing(o_.save_packing_path, c_, sim_->particles(), st_.fill_top);
    sim_->set_wall_active(walls_.flap_index, false);
    if (c_.contact.wall_memory_reset_at_opening) sim_->clear_wall_memory();
    if (!calm && o_.progress)
      std::fprintf(stderr, "\nwarning: the bed did not settle within fill.settle_max_time_s = %g s; flaps opened anyway\n",
                   c_.fill.settle_max_time_s);
  }

  bool in_upper_box(const Vec3& x) const {
    const auto& a = c_.apparatus;
    return x.z() > 0.0 && std::abs(x.x()) <= 0.5 * a.upper_width_m && std::abs(x.y()) <= 0.5 * a.upper_depth_m;
  }

  double mass_upper() const {
    const auto& p = sim_->particles();
    double m = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (in_upper_box(p.x[i])) m += p.mass[i];
    return m;
  }

  /// Mean over bands one largest diameter wide of the highest particle top in the upper box, m.
  double bed_height() const {
    const auto& p = sim_->particles();
    const double band = 2.0 * max_radius(c_.particles);
    const double w = c_.apparatus.upper_width_m;
    const int nb = std::max(1, static_cast<int>(w / band));
    std::vector<double> top(static_cast<std::size_t>(nb), 0.0);
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (!in_upper_box(p.x[i])) continue;
      const int b = std::min(nb - 1, static_cast<int>((p.x[i].x() + 0.5 * w) / w * nb));
      top[static_cast<std::size_t>(b)] = std::max(top[static_cast<std::size_t>(b)], p.x[i].z() + p.radius[i]);
    }
    double s = 0;
    for (double x : top) s += x;
    return s / nb;
  }

  void sample_loadcell() {
    const auto& p = sim_->particles();
    double up = 0, low = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (in_upper_box(p.x[i])) up += p.mass[i];
      else if (p.x[i].z() <= 0.0) low += p.mass[i];
    }
    double fz = 0;
    for (std::size_t w = 0; w < sim_->walls().size(); ++w)
      if (sim_->walls()[w].on_load_cell) fz -= sim_->wall_forces()[w].z();  // downward push on the box
    auto& lc = res_.loadcell;
    lc.time_s.push_back(sim_->time_s());
    lc.mass_upper_kg.push_back(up);
    lc.mass_lower_kg.push_back(low);
    lc.force_upper_n.push_back(fz);
  }

  void take_snapshot(const std::string& label) {
    const auto& p = sim_->particles();
    Snapshot s;
    s.label = label;
    s.time_s = sim_->time_s();
    // Stored in id order so snapshots compare directly, whatever the internal cell order.
    std::vector<std::size_t> order(p.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
    for (std::size_t i : order) {
      s.id.push_back(p.id[i]);
      s.x.push_back(p.x[i]);
      s.v.push_back(p.v[i]);
      s.w.push_back(p.w[i]);
      s.radius.push_back(p.radius[i]);
    }
    if (c_.output.vtk && !o_.out_path.empty()) {
      std::filesystem::create_directories(vtk_dir());
      char name[32];
      std::snprintf(name, sizeof name, "snap_%03zu.vtp", res_.snapshots.size());
      io::write_vtp(vtk_dir() + "/" + name, s);
      vtk_files_.push_back(name);
      vtk_times_.push_back(s.time_s);
    }
    res_.snapshots.push_back(std::move(s));
  }

  [[noreturn]] void overlap_error() const {
    std::ostringstream os;
    os << "overlap of " << 100.0 * sim_->overlap_fraction() << " % of a radius at t = " << sim_->overlap_time_s()
       << " s exceeds guards.max_overlap_fraction = " << c_.guards.max_overlap_fraction << " (E = "
       << c_.particles.youngs_modulus_pa << " Pa, CED = " << c_.contact.ced_j_m3 << " J/m3, dt = " << ts_.dt_s
       << " s): particles too soft for the cohesion or the impacts, or the time step too large";
    throw PhysicsError(os.str());
  }

  void progress() {
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - last_progress_).count() < 0.5) return;
    last_progress_ = now;
    const double t = sim_->time_s();
    const double total = (st_.phase == 0 ? c_.fill.settle_max_time_s : st_.t_open) + c_.time.flow_time_s;
    const double elapsed = std::chrono::duration<double>(now - progress_start_).count();
    const double rate = (t - progress_start_sim_t_) / std::max(elapsed, 1e-9);  // simulated s per wall s
    const double steps_per_s = rate / sim_->dt_s();
    std::fprintf(stderr, "\r[%s] t = %.4f s  %5.1f %%  %.3g steps/s  ETA %s%s   ", st_.phase == 0 ? "settle" : "flow",
                 t, 100.0 * t / total, steps_per_s, format_eta((total - t) / std::max(rate, 1e-12)).c_str(),
                 st_.phase == 0 ? " (at most; settling may end sooner)" : "");
    std::fflush(stderr);
  }

  void finish_result(double wall_s) {
    res_.mass_initial_kg = st_.mass_initial;
    const double up = mass_upper();
    res_.mass_loss_kg = st_.mass_initial - up;
    res_.mass_lower_kg = res_.loadcell.mass_lower_kg.empty() ? 0.0 : res_.loadcell.mass_lower_kg.back();
    res_.arching = res_.mass_loss_kg < c_.output.arching_mass_fraction * st_.mass_initial;
    res_.settled = st_.settled != 0;
    res_.flap_open_time_s = st_.t_open;
    res_.settled_bed_height_m = st_.settled_bed_height;
    res_.compaction_time_s = st_.compaction_time_s;
    res_.compaction_steps = st_.compaction_steps;
    res_.compaction_calm = st_.compaction_calm != 0;
    res_.end_time_s = sim_->time_s();
    res_.steps = sim_->step_count();
    res_.particle_count = static_cast<std::int64_t>(sim_->particles().size());
    res_.dt_s = ts_.dt_s;
    res_.rayleigh_time_s = ts_.rayleigh_time_s;
    res_.rayleigh_fraction = ts_.rayleigh_fraction;
    res_.wall_time_s = wall_s;
    res_.threads = o_.threads;
    res_.max_rotational_ke_settled_j = st_.max_rot_ke_settle;
  }

  /// The checkpoint file: magic "DDCKPT03" (the format version), the payload's size and its FNV-1a 64 checksum
  /// (uint64 each), then the payload (case, threads, driver state, load cell, snapshots, VTK list, particle
  /// state). Written whole through io::write_file_atomic, so a full disk leaves the previous checkpoint.
  void write_checkpoint() {
    std::ostringstream out(std::ios::binary);
    io::BinaryWriter w(out);
    w.str(c_.resolved_toml);
    w.put(static_cast<std::int32_t>(o_.threads));
    w.put(st_);
    w.vec(res_.loadcell.time_s);
    w.vec(res_.loadcell.mass_upper_kg);
    w.vec(res_.loadcell.mass_lower_kg);
    w.vec(res_.loadcell.force_upper_n);
    w.put(static_cast<std::uint64_t>(res_.snapshots.size()));
    for (const auto& s : res_.snapshots) save_snapshot(w, s);
    w.put(static_cast<std::uint64_t>(vtk_files_.size()));
    for (std::size_t k = 0; k < vtk_files_.size(); ++k) {
      w.str(vtk_files_[k]);
      w.put(vtk_times_[k]);
    }
    sim_->save_state(out);
    if (!out) throw IoError(checkpoint_path() + ": checkpoint could not be assembled in memory");
    const std::string payload = out.str();
    std::ostringstream head(std::ios::binary);
    io::BinaryWriter hw(head);
    head.write(kCheckpointMagic, 8);
    hw.put(static_cast<std::uint64_t>(payload.size()));
    hw.put(io::fnv1a64(payload));
    io::write_file_atomic(checkpoint_path(), head.str() + payload);
  }

  void load_checkpoint() {
    const std::string path = checkpoint_path();
    std::string bytes;
    try {
      bytes = io::read_input_file(path, std::uint64_t{1} << 40, "checkpoint");
    } catch (const ConfigError& e) {
      throw IoError(e.what());
    }
    if (bytes.size() < 8 || bytes.compare(0, 6, "DDCKPT") != 0) throw IoError(path + ": not a drawdown-dem checkpoint");
    const std::string magic = bytes.substr(0, 8);
    std::size_t start = 8;
    if (magic == kCheckpointMagic) {
      std::uint64_t size = 0, sum = 0;
      if (bytes.size() < 24) throw IoError(path + ": checkpoint is truncated (header)");
      std::memcpy(&size, bytes.data() + 8, 8);
      std::memcpy(&sum, bytes.data() + 16, 8);
      start = 24;
      if (size != bytes.size() - start)
        throw IoError(path + ": checkpoint is truncated or damaged (" + std::to_string(bytes.size() - start) +
                      " payload bytes, the header says " + std::to_string(size) + ")");
      if (io::fnv1a64(std::string_view(bytes).substr(start)) != sum)
        throw IoError(path + ": checkpoint is damaged (checksum mismatch)");
    } else if (magic != kCheckpointMagicV2) {  // format 02: no checksum, read as before
      throw IoError(path + ": checkpoint format " + magic.substr(6) + " is not one this build reads (02, 03)");
    }
    std::istringstream in(bytes.substr(start), std::ios::binary);
    bytes.clear();
    try {
      load_checkpoint_payload(path, in);
    } catch (const IoError& e) {
      const std::string what = e.what();
      throw IoError(what.rfind(path, 0) == 0 ? what : path + ": " + what);
    }
  }

  void load_checkpoint_payload(const std::string& path, std::istream& in) {
    io::BinaryReader r(in);
    std::string toml;
    r.str(toml);
    if (toml != c_.resolved_toml)
      throw ConfigError(path + ": checkpoint was written for a different case (or different --set overrides)");
    std::int32_t threads = 0;
    r.get(threads);
    if (threads != o_.threads)
      throw ConfigError(path + ": checkpoint was written with " + std::to_string(threads) +
                        " threads; resume with --threads " + std::to_string(threads) + " for identical results");
    r.get(st_);
    r.vec(res_.loadcell.time_s);
    r.vec(res_.loadcell.mass_upper_kg);
    r.vec(res_.loadcell.mass_lower_kg);
    r.vec(res_.loadcell.force_upper_n);
    const std::size_t samples = res_.loadcell.time_s.size();
    if (res_.loadcell.mass_upper_kg.size() != samples || res_.loadcell.mass_lower_kg.size() != samples ||
        res_.loadcell.force_upper_n.size() != samples)
      throw IoError("checkpoint is corrupt (load-cell series of different lengths)");
    std::uint64_t ns = 0;
    r.get(ns);
    if (ns > 100000) throw IoError(path + ": checkpoint is corrupt");
    for (std::uint64_t k = 0; k < ns; ++k) res_.snapshots.push_back(load_snapshot(r));
    std::uint64_t nv = 0;
    r.get(nv);
    if (nv > 100000) throw IoError(path + ": checkpoint is corrupt");
    for (std::uint64_t k = 0; k < nv; ++k) {
      std::string f;
      double t = 0;
      r.str(f);
      r.get(t);
      vtk_files_.push_back(f);
      vtk_times_.push_back(t);
    }
    if (st_.phase != 0 && st_.phase != 1)
      throw IoError("checkpoint is corrupt (phase " + std::to_string(st_.phase) + ")");
    // The driver's state as this build writes it: finite times, a snapshot index within the case's list.
    const bool times_ok = std::isfinite(st_.t_open) && std::isfinite(st_.next_sample_t) &&
                          std::isfinite(st_.next_checkpoint_t) && std::isfinite(st_.mass_initial) &&
                          std::isfinite(st_.fill_top) && std::isfinite(st_.quiet_since_t) &&
                          std::isfinite(st_.quiet_since_mass);
    if (!times_ok || st_.next_snapshot < 0 || st_.next_snapshot > static_cast<std::int64_t>(snap_times_.size()))
      throw IoError("checkpoint is corrupt (driver state)");
    walls_ = apparatus_walls(c_, st_.fill_top);
    sim_ = std::make_unique<Simulation>(Simulation::from_state(make_setup(c_, walls_, ts_, o_.threads), in));
  }

  const CaseConfig& c_;
  const RunOptions& o_;
  TimeStepInfo ts_;
  ApparatusWalls walls_;
  std::unique_ptr<Simulation> sim_;
  DriverState st_;
  RunResult res_;
  std::vector<double> snap_times_;
  std::chrono::steady_clock::time_point wall_start_;
  std::vector<std::string> vtk_files_;
  std::vector<double> vtk_times_;
  std::chrono::steady_clock::time_point last_progress_, progress_start_;
  double progress_start_sim_t_ = 0.0;
};

}  // namespace

RunResult run_drawdown(const CaseConfig& c, const RunOptions& opt) { return Runner(c, opt).run(); }

void write_unstable_run_file(const CaseConfig& c, const std::string& path, const std::string& message, int threads) {
  RunResult r;
  r.status = "unstable";
  r.stop_reason = "unstable";
  r.message = message;
  r.threads = threads;
  const auto ts = choose_time_step(c);
  r.dt_s = ts.dt_s;
  r.rayleigh_time_s = ts.rayleigh_time_s;
  r.rayleigh_fraction = ts.rayleigh_fraction;
  io::write_run_file(path, c, r);
}

}  // namespace dd
