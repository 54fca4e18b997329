#include "solver/io/liggghts_import.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>
#include <sstream>

#include "solver/core/errors.hpp"
#include "solver/run/setup.hpp"
#include "solver/sim/insertion.hpp"

namespace dd::io {
namespace {

class LineReader {
 public:
  explicit LineReader(const std::string& path) : path_(path), in_(path) {
    if (!in_) throw IoError(path + ": cannot open");
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec))
      throw ConfigError(path + ": not a regular file (a device, pipe or folder cannot be read as LIGGGHTS output)");
  }
  /// Next line; false at end of file.
  bool next(std::string& line) {
    if (!std::getline(in_, line)) return false;
    ++line_no_;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  }
  void require(std::string& line, const std::string& what) {
    if (!next(line)) fail("file ends where " + what + " was expected (truncated?)", line_no_ + 1);
  }
  [[noreturn]] void fail(const std::string& msg, std::int64_t line = -1) const {
    throw ConfigError(path_ + ":" + std::to_string(line < 0 ? line_no_ : line) + ": " + msg);
  }
  std::int64_t line_no() const { return line_no_; }
  /// Bytes from the read position to the end of the file.
  std::uint64_t bytes_left() {
    const auto pos = in_.tellg();
    std::error_code ec;
    const auto size = std::filesystem::file_size(path_, ec);
    if (pos < 0 || ec) return ~std::uint64_t{0};
    return size > static_cast<std::uint64_t>(pos) ? size - static_cast<std::uint64_t>(pos) : 0;
  }

 private:
  std::string path_;
  std::ifstream in_;
  std::int64_t line_no_ = 0;
};

std::vector<std::string> split(const std::string& s) {
  std::istringstream is(s);
  std::vector<std::string> out;
  std::string t;
  while (is >> t) out.push_back(t);
  return out;
}

bool parse_double(const std::string& s, double& v) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size()) return false;
  // Underflow is a value: LIGGGHTS writes denormals (e.g. -9.83131e-311 m/s for a particle at rest). Overflow is not.
  return !(errno == ERANGE && std::abs(v) > 1.0);
}

bool parse_int(const std::string& s, std::int64_t& v) {
  try {
    std::size_t pos = 0;
    v = std::stoll(s, &pos);
    return pos == s.size();
  } catch (...) {
    return false;
  }
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t") - a + 1);
}

bool in_upper_box(const ApparatusGeometry& a, const Vec3& x) {
  return x.z() > 0.0 && std::abs(x.x()) <= 0.5 * a.upper_width_m && std::abs(x.y()) <= 0.5 * a.upper_depth_m;
}

double sphere_mass(double density, double r) { return density * 4.0 / 3.0 * M_PI * r * r * r; }

/// As dem-run's bed height: mean over bands one largest diameter wide of the highest particle top, m.
double bed_height(const CaseConfig& c, const Snapshot& s) {
  const double band = 2.0 * max_radius(c.particles);
  const double w = c.apparatus.upper_width_m;
  const int nb = std::max(1, static_cast<int>(w / band));
  std::vector<double> top(static_cast<std::size_t>(nb), 0.0);
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    if (!in_upper_box(c.apparatus, s.x[i])) continue;
    const int b = std::min(nb - 1, static_cast<int>((s.x[i].x() + 0.5 * w) / w * nb));
    top[static_cast<std::size_t>(b)] = std::max(top[static_cast<std::size_t>(b)], s.x[i].z() + s.radius[i]);
  }
  return std::accumulate(top.begin(), top.end(), 0.0) / nb;
}

}  // namespace

std::vector<DumpFrame> read_dump_custom(const std::string& path, DumpColumns need) {
  LineReader r(path);
  std::vector<DumpFrame> frames;
  std::string line;
  // Canonical column, accepted alternative (xu: unwrapped; diameter: halved), needed in kPositions mode too.
  struct Col {
    const char* name;
    const char* alt;
    bool positional;
  };
  static const Col kCols[] = {{"id", nullptr, true},         {"x", "xu", true},           {"y", "yu", true},
                              {"z", "zu", true},             {"vx", nullptr, false},      {"vy", nullptr, false},
                              {"vz", nullptr, false},        {"omegax", nullptr, false}, {"omegay", nullptr, false},
                              {"omegaz", nullptr, false},    {"radius", "diameter", true}};
  while (r.next(line)) {
    if (trim(line).empty()) continue;
    if (trim(line) != "ITEM: TIMESTEP") r.fail("expected 'ITEM: TIMESTEP', found '" + line + "'");
    DumpFrame f;
    r.require(line, "the timestep");
    if (!parse_int(trim(line), f.timestep)) r.fail("bad timestep '" + line + "'");
    r.require(line, "ITEM: NUMBER OF ATOMS");
    if (trim(line) != "ITEM: NUMBER OF ATOMS") r.fail("expected 'ITEM: NUMBER OF ATOMS', found '" + line + "'");
    r.require(line, "the number of atoms");
    std::int64_t n = 0;
    if (!parse_int(trim(line), n) || n < 0) r.fail("bad number of atoms '" + line + "'");
    r.require(line, "ITEM: BOX BOUNDS");
    if (line.rfind("ITEM: BOX BOUNDS", 0) != 0) r.fail("expected 'ITEM: BOX BOUNDS', found '" + line + "'");
    for (int k = 0; k < 3; ++k) r.require(line, "a box bounds line");
    r.require(line, "ITEM: ATOMS");
    if (line.rfind("ITEM: ATOMS", 0) != 0) r.fail("expected 'ITEM: ATOMS <columns>', found '" + line + "'");
    const auto cols = split(line.substr(11));
    std::map<std::string, std::size_t> col;
    for (std::size_t k = 0; k < cols.size(); ++k) col[cols[k]] = k;
    constexpr std::size_t kAbsent = static_cast<std::size_t>(-1);
    std::size_t idx[11];
    bool diameter = false;
    for (int k = 0; k < 11; ++k) {
      auto it = col.find(kCols[k].name);
      if (it == col.end() && kCols[k].alt) {
        it = col.find(kCols[k].alt);
        if (it != col.end() && k == 10) diameter = true;
      }
      if (it != col.end()) {
        idx[k] = it->second;
      } else if (need == DumpColumns::kPositions && !kCols[k].positional) {
        idx[k] = kAbsent;  // velocities not needed: zero
      } else {
        r.fail(std::string("column '") + kCols[k].name + "' missing in '" + line + "'");
      }
    }
    // The header's count against the file's size (an atom line holds at least a character and its newline): a
    // header claiming 1e18 atoms is refused at once; a file cut inside its last atoms fails below, at that line.
    if (static_cast<std::uint64_t>(n) > r.bytes_left() / 2)
      r.fail("the header promises " + std::to_string(n) + " atoms, more than the " + std::to_string(r.bytes_left()) +
             " bytes left in the file can hold (truncated?)");
    for (std::int64_t a = 0; a < n; ++a) {
      r.require(line, "atom " + std::to_string(a + 1) + " of " + std::to_string(n));
      const auto tok = split(line);
      if (tok.size() != cols.size())
        r.fail("expected " + std::to_string(cols.size()) + " values, found " + std::to_string(tok.size()));
      double v[11];
      for (int k = 0; k < 11; ++k) {
        if (idx[k] == kAbsent) {
          v[k] = 0.0;
          continue;
        }
        if (!parse_double(tok[idx[k]], v[k]) || !std::isfinite(v[k]))
          r.fail(std::string("bad value '") + tok[idx[k]] + "' in column " + cols[idx[k]]);
      }
      std::int64_t id = 0;
      if (!parse_int(tok[idx[0]], id)) r.fail("bad id '" + tok[idx[0]] + "'");
      if (diameter) v[10] *= 0.5;
      if (v[10] <= 0) r.fail("radius must be positive");
      f.id.push_back(id);
      f.x.emplace_back(v[1], v[2], v[3]);
      f.v.emplace_back(v[4], v[5], v[6]);
      f.w.emplace_back(v[7], v[8], v[9]);
      f.radius.push_back(v[10]);
      f.line.push_back(r.line_no());
    }
    frames.push_back(std::move(f));
  }
  if (frames.empty()) r.fail("no frame in the dump (empty file?)", 1);
  return frames;
}

MassSeries read_mass_file(const std::string& path) {
  LineReader r(path);
  MassSeries m;
  std::string line;
  std::size_t ncols = 0;
  while (r.next(line)) {
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const auto tok = split(t);
    if (tok.size() < 2) r.fail("expected at least 2 columns (time_s mass_upper_kg), found " + std::to_string(tok.size()));
    if (ncols == 0) ncols = tok.size();
    if (tok.size() != ncols)
      r.fail("expected " + std::to_string(ncols) + " columns as on the first row, found " + std::to_string(tok.size()));
    std::vector<double> v(tok.size());
    for (std::size_t k = 0; k < tok.size(); ++k)
      if (!parse_double(tok[k], v[k]) || !std::isfinite(v[k]))
        r.fail("bad number '" + tok[k] + "' (finite numbers only)");
    m.time_s.push_back(v[0]);
    m.mass_upper_kg.push_back(v[1]);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    m.mass_lower_kg.push_back(v.size() > 2 ? v[2] : nan);
    m.ke_translational_j.push_back(v.size() > 3 ? v[3] : nan);
    m.ke_rotational_j.push_back(v.size() > 4 ? v[4] : nan);
  }
  if (m.time_s.empty()) r.fail("no data row (empty or truncated file)", 1);
  return m;
}

LiggghtsImportInputs read_export_info(const std::string& dir) {
  namespace fs = std::filesystem;
  const std::string path = (fs::path(dir) / "liggghts_export.txt").string();
  LineReader r(path);
  LiggghtsImportInputs in;
  std::string line;
  bool have_dt = false;
  while (r.next(line)) {
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const auto eq = t.find('=');
    if (eq == std::string::npos) r.fail("expected 'key = value', found '" + t + "'");
    const std::string key = trim(t.substr(0, eq)), val = trim(t.substr(eq + 1));
    if (key == "dt_s") {
      if (!parse_double(val, in.dt_s) || !(in.dt_s > 0) || !std::isfinite(in.dt_s))
        r.fail("bad dt_s '" + val + "' (a finite number > 0)");
      have_dt = true;
    } else if (key == "open_step") {
      if (!parse_int(val, in.open_step)) r.fail("bad open_step '" + val + "'");
    } else if (key == "mass_file") {
      in.mass_file = (fs::path(dir) / val).string();
    } else if (key == "snapshot") {
      const auto tok = split(val);
      if (tok.size() != 2) r.fail("expected 'snapshot = <label> <file>'");
      in.snapshot_labels.push_back(tok[0]);
      in.snapshot_files.push_back((fs::path(dir) / tok[1]).string());
    }  // other keys (end_step, particle_count) are informative
  }
  if (!have_dt) r.fail("dt_s missing", 1);
  if (in.snapshot_files.size() < 2) r.fail("at least two snapshots (settled and end) are needed", 1);
  return in;
}

RunResult import_liggghts_run(const CaseConfig& c, const LiggghtsImportInputs& in) {
  if (in.snapshot_files.size() < 2 || in.snapshot_files.size() != in.snapshot_labels.size())
    throw ConfigError("a LIGGGHTS import needs labelled snapshots, at least the settled and the end state");
  if (!(in.dt_s > 0) || !std::isfinite(in.dt_s))
    throw ConfigError("a LIGGGHTS import needs a finite time step dt_s > 0");
  RunResult r;
  r.message = "imported from LIGGGHTS dumps";
  const double rho = c.particles.density_kg_m3;
  for (std::size_t k = 0; k < in.snapshot_files.size(); ++k) {
    const auto frames = read_dump_custom(in.snapshot_files[k]);
    const DumpFrame& f = frames.back();
    Snapshot s;
    s.label = in.snapshot_labels[k];
    s.time_s = static_cast<double>(f.timestep) * in.dt_s;
    std::vector<std::size_t> order(f.id.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return f.id[a] < f.id[b]; });
    for (std::size_t i : order) {
      s.id.push_back(f.id[i] - 1);  // LIGGGHTS ids start at 1
      s.x.push_back(f.x[i] - in.frame_offset_m);
      s.v.push_back(f.v[i]);
      s.w.push_back(f.w[i]);
      s.radius.push_back(f.radius[i]);
    }
    r.snapshots.push_back(std::move(s));
  }
  auto mass_in = [&](const Snapshot& s, bool upper) {
    double m = 0;
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      const bool up = in_upper_box(c.apparatus, s.x[i]);
      if (upper ? up : (!up && s.x[i].z() <= 0.0)) m += sphere_mass(rho, s.radius[i]);
    }
    return m;
  };
  const Snapshot& first = r.snapshots.front();
  const Snapshot& last = r.snapshots.back();
  r.mass_initial_kg = mass_in(first, true);
  r.mass_loss_kg = r.mass_initial_kg - mass_in(last, true);
  r.mass_lower_kg = mass_in(last, false);
  r.arching = r.mass_loss_kg < c.output.arching_mass_fraction * r.mass_initial_kg;
  r.settled = false;  // no kinetic-energy criterion in the deck: the flaps open at a fixed time
  r.flap_open_time_s = in.open_step > 0 ? static_cast<double>(in.open_step) * in.dt_s : first.time_s;
  r.settled_bed_height_m = bed_height(c, first);
  r.end_time_s = last.time_s;
  r.steps = std::llround(last.time_s / in.dt_s);
  r.particle_count = static_cast<std::int64_t>(first.id.size());
  const TimeStepInfo ts = choose_time_step(c);
  r.dt_s = in.dt_s;
  r.rayleigh_time_s = ts.rayleigh_time_s;
  r.rayleigh_fraction = in.dt_s / ts.rayleigh_time_s;
  r.wall_time_s = in.wall_time_s;
  r.threads = in.ranks;
  if (!in.mass_file.empty()) {
    const MassSeries m = read_mass_file(in.mass_file);
    r.loadcell.time_s = m.time_s;
    r.loadcell.mass_upper_kg = m.mass_upper_kg;
    r.loadcell.mass_lower_kg = m.mass_lower_kg;
    // The deck does not record the wall force: NaN marks it as missing.
    r.loadcell.force_upper_n.assign(m.time_s.size(), std::numeric_limits<double>::quiet_NaN());
    for (std::size_t k = 0; k < m.time_s.size(); ++k)
      if (m.time_s[k] <= r.flap_open_time_s + 0.5 * in.dt_s)
        r.max_rotational_ke_settled_j = std::max(r.max_rotational_ke_settled_j,
                                                 std::isfinite(m.ke_rotational_j[k]) ? m.ke_rotational_j[k] : 0.0);
  }
  return r;
}

std::string settled_dump_file(const LiggghtsImportInputs& in) {
  if (in.snapshot_files.empty()) throw ConfigError("the export info lists no snapshot");
  for (std::size_t k = 0; k < in.snapshot_labels.size() && k < in.snapshot_files.size(); ++k)
    if (in.snapshot_labels[k] == "settled") return in.snapshot_files[k];
  return in.snapshot_files.front();
}

Packing packing_from_dump(const CaseConfig& c, const std::string& path, const Vec3& offset, std::int64_t timestep) {
  const auto frames = read_dump_custom(path, DumpColumns::kPositions);
  const DumpFrame* f = &frames.back();
  if (timestep >= 0) {
    f = nullptr;
    for (const auto& fr : frames)
      if (fr.timestep == timestep) f = &fr;
    if (!f) throw ConfigError(path + ": no frame with timestep " + std::to_string(timestep));
  }
  if (f->id.empty()) throw ConfigError(path + ": timestep " + std::to_string(f->timestep) + " holds no atoms");
  const double rmin = min_radius(c.particles), rmax = max_radius(c.particles);
  constexpr double kDigits = 5e-6;  // half a unit of the 6th significant digit, relative
  const auto& a = c.apparatus;
  const double hw = 0.5 * a.upper_width_m, hd = 0.5 * a.upper_depth_m, tol = c.guards.max_overlap_fraction;
  auto where = [&](std::size_t i) {
    std::ostringstream os;
    os << path << ":" << f->line[i] << ": atom id " << f->id[i];
    return os.str();
  };
  auto g6 = [](double v) {
    std::ostringstream os;
    os.precision(6);
    os << v;
    return os.str();
  };
  std::vector<std::size_t> order(f->id.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t p, std::size_t q) { return f->id[p] < f->id[q]; });
  Packing out;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const std::size_t i = order[k];
    if (k > 0 && f->id[i] == f->id[order[k - 1]]) throw ConfigError(where(i) + ": the id appears twice in the frame");
    double r = f->radius[i];
    if (r < rmin * (1 - kDigits) || r > rmax * (1 + kDigits))
      throw ConfigError(where(i) + ": radius " + g6(r) + " m is outside the case's distribution [" + g6(rmin) + ", " +
                        g6(rmax) + "] m");
    r = std::clamp(r, rmin, rmax);
    const Vec3 x = f->x[i] - offset;
    const bool centre_in = std::abs(x.x()) <= hw && std::abs(x.y()) <= hd && x.z() >= 0.0;
    const double reach = std::max({std::abs(x.x()) + r - hw, std::abs(x.y()) + r - hd, r - x.z()});
    if (!centre_in || reach > tol * r) {
      std::ostringstream os;
      os << where(i) << ": centre (" << g6(x.x()) << ", " << g6(x.y()) << ", " << g6(x.z()) << ") m in our frame "
         << (centre_in ? "is inside the upper box, but the sphere reaches " + g6(reach) + " m into a wall (more than "
                             "guards.max_overlap_fraction = " + g6(tol) + " of its radius)"
                       : std::string("lies outside the upper box"))
         << " (|x| <= " << g6(hw) << ", |y| <= " << g6(hd) << ", z >= 0 m); check --frame-offset and the case";
      throw ConfigError(os.str());
    }
    out.particles.add(f->id[i] - 1, x, r, c.particles.density_kg_m3);  // LIGGGHTS ids start at 1
    out.fill_top_z_m = std::max(out.fill_top_z_m, x.z() + r);
  }
  return out;
}

}  // namespace dd::io
