#include "solver/io/liggghts_export.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "solver/core/errors.hpp"
#include "solver/io/run_file.hpp"
#include "solver/io/safe_file.hpp"
#include "solver/geometry/apparatus.hpp"
#include "solver/run/setup.hpp"
#include "solver/sim/insertion.hpp"
#include "solver/sim/simulation.hpp"

namespace dd::io {
namespace {

constexpr int kTypes = 4;
/// particletemplate/sphere and insert/pack seeds must be primes > 10000 (LIGGGHTS checks this).
constexpr long kPrimes[] = {15485863, 15485867, 15485917, 15485927, 15485933, 15485941, 15485959, 15485989,
                            15485993, 15486013, 15486041, 15486047, 15486059, 15486071, 15486101, 15486139};

std::string g17(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}
std::string g8(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.8g", x);
  return b;
}

const char* rolling_keyword(RollingModel m) {
  switch (m) {
    case RollingModel::kCdt: return "cdt";
    case RollingModel::kEpsd: return "epsd";
    case RollingModel::kEpsd2: return "epsd2";
    default: return "";
  }
}

/// "model hertz tangential history [cohesion sjkr|sjkr2 [tangential_reduce on]] [rolling_friction ...]".
std::string model_keywords(const CaseConfig& c) {
  std::string s = "model hertz tangential history";
  if (c.contact.cohesion_model != CohesionModel::kNone) {
    s += c.contact.cohesion_model == CohesionModel::kSjkr ? " cohesion sjkr" : " cohesion sjkr2";
    if (c.contact.cohesion_reduces_limits) s += " tangential_reduce on";
  }
  if (c.contact.rolling_model != RollingModel::kNone) s += std::string(" rolling_friction ") + rolling_keyword(c.contact.rolling_model);
  return s;
}

const WallMaterial& wall_of_type(const CaseConfig& c, int type) {
  if (type == kTypeUpperBox) return c.walls_upper_box;
  if (type == kTypeFlaps) return c.walls_flaps;
  return c.walls_lower_box;
}

/// A peratomtypepair matrix: (1,1) from the particle value, (1,k) and (k,1) from wall group k, wall-wall
/// entries (never used) repeat the particle value.
template <class PP, class PW>
std::string pair_matrix(const CaseConfig& c, const char* name, PP pp, PW pw) {
  std::string s = "fix m_" + std::string(name) + " all property/global " + name + " peratomtypepair " +
                  std::to_string(kTypes);
  for (int i = 1; i <= kTypes; ++i) {
    s += " &\n   ";
    for (int j = 1; j <= kTypes; ++j) {
      double v;
      if (i == kTypeParticle && j == kTypeParticle) v = pp();
      else if (i == kTypeParticle) v = pw(wall_of_type(c, j));
      else if (j == kTypeParticle) v = pw(wall_of_type(c, i));
      else v = pp();
      s += " " + g8(v);
    }
  }
  return s + "\n";
}

std::string snapshot_dump(const std::string& file) {
  return "write_dump all custom " + file + " id type x y z vx vy vz omegax omegay omegaz radius\n";
}

}  // namespace

std::vector<LiggghtsSizeClass> liggghts_size_classes(const ParticleSpec& p, int classes) {
  std::vector<LiggghtsSizeClass> out;
  if (p.radius_distribution == "uniform") {
    const int k = p.radius_max_m > p.radius_min_m ? std::max(1, classes) : 1;
    const double w = (p.radius_max_m - p.radius_min_m) / k;
    for (int i = 0; i < k; ++i) out.push_back({p.radius_min_m + (i + 0.5) * w, 1.0 / k, 0.0});
  } else {
    for (std::size_t i = 0; i < p.radii_m.size(); ++i) out.push_back({p.radii_m[i], p.number_fractions[i], 0.0});
  }
  double total = 0;
  for (auto& s : out) total += s.number_fraction * std::pow(s.radius_m, 3);
  for (auto& s : out) s.mass_fraction = s.number_fraction * std::pow(s.radius_m, 3) / total;
  return out;
}

/// The candidate extensions (docs/solver.md "Candidate extensions") are not mapped: the deck uses LIGGGHTS
/// 3.8's hertz/history/sjkr/rolling_friction models, whose rolling limits never include the cohesion, and we
/// know of no LIGGGHTS 3.8 liquid-bridge model with this force law, rupture distance and touch-to-rupture
/// hysteresis. Refuse rather than export a different model.
static void check_exportable(const CaseConfig& c) {
  const auto& k = c.contact;
  // The deck would need a second settling phase with other contact laws; the compacted bed itself can go instead.
  if (c.fill.compaction != "none")
    throw ConfigError("--export-liggghts: fill.compaction = \"" + c.fill.compaction + "\" is not written into the "
                      "deck; save the compacted bed with dem-run CASE --save-packing pack.h5 and export with "
                      "--set fill.compaction=none --set fill.packing_file=pack.h5");
  if (k.cohesion_model == CohesionModel::kLuding)
    throw ConfigError("--export-liggghts: contact.cohesion_model = \"luding\" has no LIGGGHTS 3.8 equivalent; use "
                      "\"sjkr\", \"sjkr2\" or \"none\" to export");
  // Its attraction remembers the contact's largest past force; LIGGGHTS 3.8's sjkr has no per-contact memory.
  if (k.cohesion_model == CohesionModel::kSjkrConsolidation)
    throw ConfigError("--export-liggghts: contact.cohesion_model = \"sjkr_consolidation\" has no LIGGGHTS 3.8 "
                      "equivalent (its cohesion remembers each contact's largest past force); use \"sjkr\" (the "
                      "same model at contact.consolidation_coefficient = 0), \"sjkr2\" or \"none\" to export");
  if (capillary_constants(c).on)
    throw ConfigError("--export-liggghts: contact.capillary_model = \"willett\" (with "
                      "contact.capillary_surface_tension_n_m > 0) has no LIGGGHTS 3.8 equivalent; set "
                      "contact.capillary_model = \"none\" or contact.capillary_surface_tension_n_m = 0 to export");
  if (k.rolling_cohesion_weight != 0.0 && k.rolling_model != RollingModel::kNone &&
      k.cohesion_model != CohesionModel::kNone)
    throw ConfigError("--export-liggghts: contact.rolling_cohesion_weight = " + g8(k.rolling_cohesion_weight) +
                      " has no LIGGGHTS 3.8 equivalent (its rolling limits never include the cohesion); set it "
                      "to 0 to export");
}

LiggghtsDeckInput liggghts_deck_input(const CaseConfig& c, const LiggghtsExportOptions& o) {
  check_exportable(c);
  LiggghtsDeckInput in;
  double top = 0.0;
  if (!c.fill.packing_file.empty()) {  // a settled packing saved by dem-run --save-packing
    auto pk = read_packing(c.fill.packing_file, c);
    in.particles = std::move(pk.particles);
    top = pk.fill_top_z_m;
  } else {
    auto ins = insert_upper_box(c, particle_count_for_fill(c));
    in.particles = std::move(ins.particles);
    top = ins.top_z_m;
  }
  const ApparatusWalls aw = apparatus_walls(c, top);
  in.walls = aw.walls;
  in.domain = aw.domain;
  const TimeStepInfo ts = choose_time_step(c);
  in.dt_s = ts.dt_s;
  const double t_open = o.open_time_s >= 0 ? o.open_time_s : c.fill.settle_max_time_s;
  in.open_step = std::llround(t_open / in.dt_s);
  in.flow_steps = std::llround(c.time.flow_time_s / in.dt_s);
  std::vector<double> times = c.output.snapshot_times_s;
  std::sort(times.begin(), times.end());
  for (double t : times) {
    if (t >= c.time.flow_time_s) continue;
    in.snapshot_steps.push_back(in.open_step + std::llround(t / in.dt_s));
    char label[48];
    std::snprintf(label, sizeof label, "t_after_opening=%.4g", t);
    in.snapshot_labels.push_back(label);
  }
  in.skin_m = default_verlet_skin_m(min_radius(c.particles));  // as dd::Simulation chooses it
  return in;
}

std::string stl_of_rects(const std::string& solid_name, const std::vector<const RectWall*>& rects) {
  std::ostringstream os;
  os.precision(17);
  os << "solid " << solid_name << "\n";
  auto facet = [&](const Vec3& a, const Vec3& b, const Vec3& c) {
    const Vec3 n = (b - a).cross(c - a).normalized();
    os << " facet normal " << n.x() << " " << n.y() << " " << n.z() << "\n  outer loop\n";
    for (const Vec3* v : {&a, &b, &c}) os << "   vertex " << v->x() << " " << v->y() << " " << v->z() << "\n";
    os << "  endloop\n endfacet\n";
  };
  for (const RectWall* w : rects) {
    const Vec3 du = w->half_u * w->u, dv = w->half_v * w->v;
    const Vec3 p0 = w->centre - du - dv, p1 = w->centre + du - dv, p2 = w->centre + du + dv, p3 = w->centre - du + dv;
    facet(p0, p1, p2);
    facet(p0, p2, p3);
  }
  os << "endsolid " << solid_name << "\n";
  return os.str();
}

std::string liggghts_deck(const CaseConfig& c, const LiggghtsExportOptions& o, const LiggghtsDeckInput& in) {
  const auto& p = c.particles;
  const auto& a = c.apparatus;
  const bool cohesion = c.contact.cohesion_model != CohesionModel::kNone;
  const std::string models = model_keywords(c);
  const std::int64_t print_every =
      o.mass_interval_steps > 0 ? o.mass_interval_steps
                                : std::max<std::int64_t>(1, std::llround(c.output.loadcell_interval_s / in.dt_s));
  std::ostringstream d;
  d << "# LIGGGHTS 3.8 input deck written by dem-run --export-liggghts (drawdown-dem; docs/liggghts.md).\n"
    << "# Case: " << c.source_path << ", seed " << c.seed << "; the case as run is case.toml beside this file.\n"
    << "# Run:  mpirun --allow-run-as-root -np 1 liggghts -in in.drawdown   (from this directory)\n"
    << "# Then: dem-import-liggghts --dir . --out run.h5   (our HDF5 run file from the dumps and mass.txt)\n"
    << "# Equivalent to our solver: same particles (" << in.particles.size() << ", "
    << (o.insertion == LiggghtsInsertion::kLattice ? "read from particles.data: the very lattice our insertion builds"
                                                   : "inserted by fix insert/pack from discrete size classes")
    << "), contact models (" << models << "),\n"
    << "# per-type-pair coefficients (type 1 particles, 2 upper box, 3 flaps, 4 lower box), walls (STL meshes of\n"
    << "# the same rectangles), time step dt = " << g8(in.dt_s) << " s.\n"
    << "# Not identical: the flaps open at the fixed time t = " << g8(in.open_step * in.dt_s)
    << " s (LIGGGHTS has no kinetic-energy criterion in a deck);\n"
    << "# pair contact memory is cleared at neighbour rebuilds (ours: at separation); meshes handle edges and\n"
    << "# seams their own way; the load cell's force is not recorded (only the mass in the upper box).\n"
    << "# Size classes (radius m, number fraction, mass fraction):\n";
  const auto classes = liggghts_size_classes(p, o.radius_classes);
  for (const auto& s : classes)
    d << "#   " << g8(s.radius_m) << "  " << g8(s.number_fraction) << "  " << g8(s.mass_fraction) << "\n";
  d << "\natom_style granular\natom_modify map array\nboundary f f f\nnewton off\ncommunicate single vel yes\n"
    << "units si\n";
  if (p.youngs_modulus_pa < 5e6 || c.walls_upper_box.youngs_modulus_pa < 5e6 || c.walls_flaps.youngs_modulus_pa < 5e6 ||
      c.walls_lower_box.youngs_modulus_pa < 5e6)
    d << "soft_particles yes\n";
  d << "\n";
  if (o.insertion == LiggghtsInsertion::kLattice) {
    d << "read_data particles.data\n";
  } else {
    d << "region domain block " << g17(in.domain.lo.x()) << " " << g17(in.domain.hi.x()) << " " << g17(in.domain.lo.y())
      << " " << g17(in.domain.hi.y()) << " " << g17(in.domain.lo.z()) << " " << g17(in.domain.hi.z()) << " units box\n"
      << "create_box " << kTypes << " domain\n";
  }
  d << "neighbor " << g8(in.skin_m) << " bin\nneigh_modify delay 0\n\n";
  d << "fix m_youngsModulus all property/global youngsModulus peratomtype " << g8(p.youngs_modulus_pa);
  for (int t = 2; t <= kTypes; ++t) d << " " << g8(wall_of_type(c, t).youngs_modulus_pa);
  d << "\nfix m_poissonsRatio all property/global poissonsRatio peratomtype " << g8(p.poisson_ratio);
  for (int t = 2; t <= kTypes; ++t) d << " " << g8(wall_of_type(c, t).poisson_ratio);
  d << "\n";
  d << pair_matrix(c, "coefficientRestitution", [&] { return p.restitution; },
                   [&](const WallMaterial& w) { return w.restitution; });
  d << pair_matrix(c, "coefficientFriction", [&] { return c.contact.friction_pp; },
                   [&](const WallMaterial& w) { return w.friction; });
  if (c.contact.rolling_model != RollingModel::kNone)
    d << pair_matrix(c, "coefficientRollingFriction", [&] { return c.contact.rolling_friction; },
                     [&](const WallMaterial& w) { return c.wall_rolling(w); });
  if (c.contact.rolling_model == RollingModel::kEpsd)
    d << pair_matrix(c, "coefficientRollingViscousDamping", [&] { return c.contact.rolling_viscous_damping; },
                     [&](const WallMaterial&) { return c.contact.rolling_viscous_damping; });
  if (cohesion)
    d << pair_matrix(c, "cohesionEnergyDensity", [&] { return c.contact.ced_j_m3; },
                     [&](const WallMaterial& w) { return c.wall_aed(w); });
  d << "\npair_style gran " << models << "\npair_coeff * *\ntimestep " << g17(in.dt_s) << "\n"
    << "fix gravi all gravity 9.81 vector 0.0 0.0 -1.0\n\n";
  d << "fix upper_box all mesh/surface file upper_box.stl type " << kTypeUpperBox << "\n"
    << "fix flaps all mesh/surface file flaps.stl type " << kTypeFlaps << "\n"
    << "fix lower_box all mesh/surface file lower_box.stl type " << kTypeLowerBox << "\n"
    << "# LIGGGHTS 3.8 allows one mesh wall/gran fix: the flaps leave by replacing it with one without them\n"
    << "fix walls all wall/gran " << models << " mesh n_meshes 3 meshes upper_box flaps lower_box\n\n";
  if (o.insertion == LiggghtsInsertion::kPack) {
    std::size_t k = 0;
    for (const auto& s : classes) {
      d << "fix pts" << k + 1 << " all particletemplate/sphere " << kPrimes[k % 14] << " atom_type 1 density constant "
        << g8(p.density_kg_m3) << " radius constant " << g17(s.radius_m) << "\n";
      ++k;
    }
    d << "fix pdd all particledistribution/discrete " << kPrimes[14] << " " << classes.size();
    for (std::size_t i = 0; i < classes.size(); ++i) d << " pts" << i + 1 << " " << g8(classes[i].mass_fraction);
    const double r_max = max_radius(p);
    d << "\nregion fill_region block " << g17(-0.5 * a.upper_width_m + r_max) << " " << g17(0.5 * a.upper_width_m - r_max)
      << " " << g17(-0.5 * a.upper_depth_m + r_max) << " " << g17(0.5 * a.upper_depth_m - r_max) << " " << g17(r_max)
      << " " << g17(in.walls.front().centre.z() * 2 - r_max) << " units box\n"
      << "fix ins all insert/pack seed " << kPrimes[15] << " distributiontemplate pdd insert_every once overlapcheck yes"
      << " all_in yes particles_in_region " << in.particles.size() << " region fill_region\n";
  }
  d << "fix integr all nve/sphere\n\n"
    << "region upper_region block " << g17(-0.5 * a.upper_width_m) << " " << g17(0.5 * a.upper_width_m) << " "
    << g17(-0.5 * a.upper_depth_m) << " " << g17(0.5 * a.upper_depth_m) << " 0.0 INF units box\n"
    << "region lower_region block INF INF INF INF INF 0.0 units box\n"
    << "compute erot all erotate/sphere\n"
    << "variable t equal step*dt\nvariable m_upper equal mass(all,upper_region)\n"
    << "variable m_lower equal mass(all,lower_region)\nvariable e_trans equal ke\nvariable e_rot equal c_erot\n"
    << "fix loadcell all print " << print_every
    << " \"${t} ${m_upper} ${m_lower} ${e_trans} ${e_rot}\" file mass.txt screen no title"
    << " \"# time_s mass_upper_kg mass_lower_kg ke_translational_j ke_rotational_j\"\n"
    << "thermo_style custom step atoms ke c_erot cpu\nthermo " << o.thermo_interval_steps
    << "\nthermo_modify lost ignore norm no\n\n";
  d << "# settling with the flaps closed\nrun " << in.open_step << "\n" << snapshot_dump("snap_settled.dump")
    << "# open the flaps (the wall contact memory starts afresh here)\nunfix walls\nunfix flaps\n"
    << "fix walls_open all wall/gran " << models << " mesh n_meshes 2 meshes upper_box lower_box\n";
  std::int64_t at = in.open_step;
  for (std::size_t k = 0; k < in.snapshot_steps.size(); ++k) {
    d << "run " << in.snapshot_steps[k] - at << "\n" << snapshot_dump("snap_" + std::to_string(k + 1) + ".dump");
    at = in.snapshot_steps[k];
  }
  d << "run " << in.open_step + in.flow_steps - at << "\n" << snapshot_dump("snap_end.dump");
  return d.str();
}

LiggghtsExportResult export_liggghts(const CaseConfig& c, const std::string& dir, const LiggghtsExportOptions& o) {
  check_exportable(c);  // before anything is written
  namespace fs = std::filesystem;
  std::error_code ec;
  const bool dir_existed = fs::exists(dir, ec);
  fs::create_directories(dir, ec);
  if (ec) throw IoError(dir + ": cannot create directory: " + ec.message());
  // The deck appears whole or not at all: every file is written to a temporary and checked, then all are renamed.
  OutputSet outputs;
  struct RemoveNewDir {  // a folder this call created stays only if the deck was published into it
    const std::string& dir;
    bool armed;
    ~RemoveNewDir() {
      std::error_code e;
      if (armed) fs::remove(dir, e);  // only removes an empty folder
    }
  } remove_new_dir{dir, !dir_existed};
  const LiggghtsDeckInput in = liggghts_deck_input(c, o);
  LiggghtsExportResult res;
  auto write = [&](const std::string& name, const std::string& text) {
    const std::string path = (fs::path(dir) / name).string();
    outputs.add(path, text);
    res.files.push_back(name);
  };
  write("in.drawdown", liggghts_deck(c, o, in));
  std::vector<const RectWall*> upper, flaps, lower;
  for (const auto& w : in.walls) {
    if (w.material == kMaterialUpperBox) upper.push_back(&w);
    else if (w.material == kMaterialFlaps) flaps.push_back(&w);
    else lower.push_back(&w);
  }
  write("upper_box.stl", stl_of_rects("upper_box", upper));
  write("flaps.stl", stl_of_rects("flaps", flaps));
  write("lower_box.stl", stl_of_rects("lower_box", lower));
  if (o.insertion == LiggghtsInsertion::kLattice) {
    std::ostringstream os;
    os << "LIGGGHTS data file (atom_style granular) written by drawdown-dem: the initial lattice of seed " << c.seed
       << "; LIGGGHTS id = our id + 1\n\n"
       << in.particles.size() << " atoms\n" << kTypes << " atom types\n\n"
       << g17(in.domain.lo.x()) << " " << g17(in.domain.hi.x()) << " xlo xhi\n"
       << g17(in.domain.lo.y()) << " " << g17(in.domain.hi.y()) << " ylo yhi\n"
       << g17(in.domain.lo.z()) << " " << g17(in.domain.hi.z()) << " zlo zhi\n\nAtoms\n\n";
    const auto& pp = in.particles;
    for (std::size_t i = 0; i < pp.size(); ++i)
      os << pp.id[i] + 1 << " " << kTypeParticle << " " << g17(2.0 * pp.radius[i]) << " " << g17(c.particles.density_kg_m3)
         << " " << g17(pp.x[i].x()) << " " << g17(pp.x[i].y()) << " " << g17(pp.x[i].z()) << "\n";
    write("particles.data", os.str());
  }
  write("case.toml", c.resolved_toml);
  std::ostringstream info;
  info << "# drawdown-dem LIGGGHTS export: read by dem-import-liggghts\n"
       << "dt_s = " << g17(in.dt_s) << "\nopen_step = " << in.open_step << "\nend_step = " << in.open_step + in.flow_steps
       << "\nparticle_count = " << in.particles.size() << "\nmass_file = mass.txt\n"
       << "snapshot = settled snap_settled.dump\n";
  for (std::size_t k = 0; k < in.snapshot_steps.size(); ++k)
    info << "snapshot = " << in.snapshot_labels[k] << " snap_" << k + 1 << ".dump\n";
  info << "snapshot = end snap_end.dump\n";
  write("liggghts_export.txt", info.str());
  outputs.commit();
  remove_new_dir.armed = false;
  res.particle_count = static_cast<std::int64_t>(in.particles.size());
  res.dt_s = in.dt_s;
  res.total_steps = in.open_step + in.flow_steps;
  return res;
}

}  // namespace dd::io
