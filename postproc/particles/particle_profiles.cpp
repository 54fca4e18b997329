#include "postproc/particles/particle_profiles.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <sstream>
#include <unordered_map>

#include "postproc/errors.hpp"
#include "solver/geometry/frame.hpp"

namespace dd::postproc {

namespace {

/// Particle indices hashed by cubic cell of side `cell`; near(x, f) calls f(j) for every particle in the 27 cells
/// around x until f returns true.
struct CellGrid {
  explicit CellGrid(double cell_m) : cell(cell_m) {}
  std::array<long, 3> key(const Eigen::Vector3d& x) const {
    return {static_cast<long>(std::floor(x.x() / cell)), static_cast<long>(std::floor(x.y() / cell)),
            static_cast<long>(std::floor(x.z() / cell))};
  }
  static std::size_t hash(const std::array<long, 3>& k) {
    return (static_cast<std::size_t>(k[0]) * 73856093u) ^ (static_cast<std::size_t>(k[1]) * 19349663u) ^
           (static_cast<std::size_t>(k[2]) * 83492791u);
  }
  void add(std::size_t i, const Eigen::Vector3d& x) { cells[hash(key(x))].push_back(i); }
  template <class F>
  void near(const Eigen::Vector3d& x, F&& f) const {
    const auto k = key(x);
    for (long dx = -1; dx <= 1; ++dx)
      for (long dy = -1; dy <= 1; ++dy)
        for (long dz = -1; dz <= 1; ++dz) {
          auto it = cells.find(hash({k[0] + dx, k[1] + dy, k[2] + dz}));
          if (it == cells.end()) continue;
          for (std::size_t j : it->second)
            if (f(j)) return;
        }
  }
  double cell;
  std::unordered_map<std::size_t, std::vector<std::size_t>> cells;
};

/// Marks particles with no other centre within `reach` (cell = reach).
std::vector<char> isolated_flags(const Particles& p, double reach) {
  CellGrid grid(reach);
  grid.cells.reserve(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) grid.add(i, p.position_m[i]);
  std::vector<char> iso(p.size(), 1);
  const double r2 = reach * reach;
  for (std::size_t i = 0; i < p.size(); ++i)
    grid.near(p.position_m[i], [&](std::size_t j) {
      if (j != i && (p.position_m[j] - p.position_m[i]).squaredNorm() < r2) iso[i] = 0;
      return !iso[i];
    });
  return iso;
}

/// Of the particles with `keep` set, those connected to the upper box's floor (z = 0) through touching ones
/// (centres closer than 1.05 (r_i + r_j)): a breadth-first search from the particles that lie on the floor. A
/// cluster held up by a wall, or still falling, is not part of the bed.
std::vector<char> connected_to_floor(const Particles& p, const std::vector<char>& keep, double cell) {
  CellGrid grid(cell);
  std::vector<char> bed(p.size(), 0);
  std::vector<std::size_t> queue;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!keep[i]) continue;
    grid.add(i, p.position_m[i]);
    if (p.position_m[i].z() - p.radius_m[i] < 0.25 * p.radius_m[i]) {
      bed[i] = 1;
      queue.push_back(i);
    }
  }
  for (std::size_t q = 0; q < queue.size(); ++q) {
    const std::size_t i = queue[q];
    grid.near(p.position_m[i], [&](std::size_t j) {
      const double reach = 1.05 * (p.radius_m[i] + p.radius_m[j]);
      if (!bed[j] && (p.position_m[j] - p.position_m[i]).squaredNorm() < reach * reach) {
        bed[j] = 1;
        queue.push_back(j);
      }
      return false;
    });
  }
  return bed;
}

/// One banded extreme: per slice (y) and band (along b) the maximum of `value`; mean over the slices.
/// `empty_value` (if finite) stands in for a slice with no particle in the band; otherwise such slices are
/// ignored, and a band needs at least half of the slices.
struct Candidate {
  double b, y, value;
};
std::vector<Eigen::Vector2d> banded_extreme(const std::vector<Candidate>& cands, double b0, double b1,
                                            double band, double y0, double y1, double slice,
                                            double empty_value) {
  const int nb = std::max(1, static_cast<int>(std::floor((b1 - b0) / band)));
  const int ns = std::max(1, static_cast<int>(std::round((y1 - y0) / slice)));
  const double bw = (b1 - b0) / nb, sw = (y1 - y0) / ns;
  std::vector<double> best(static_cast<std::size_t>(nb * ns), -1e300);
  for (const auto& c : cands) {
    const int ib = static_cast<int>(std::floor((c.b - b0) / bw));
    const int is = std::clamp(static_cast<int>(std::floor((c.y - y0) / sw)), 0, ns - 1);
    if (ib < 0 || ib >= nb) continue;
    double& cell = best[static_cast<std::size_t>(ib * ns + is)];
    cell = std::max(cell, c.value);
  }
  std::vector<Eigen::Vector2d> out;
  for (int ib = 0; ib < nb; ++ib) {
    double sum = 0;
    int n = 0;
    for (int is = 0; is < ns; ++is) {
      double v = best[static_cast<std::size_t>(ib * ns + is)];
      if (v < -1e299) {
        if (!std::isfinite(empty_value)) continue;
        v = empty_value;
      }
      sum += v;
      ++n;
    }
    if (n == 0 || 2 * n < ns) continue;
    out.emplace_back(b0 + (ib + 0.5) * bw, sum / n);
  }
  return out;
}

}  // namespace

void BandOptions::validate() const {
  std::ostringstream bad;
  if (!(band_width_diameters > 0.0)) bad << "band_width_diameters = " << band_width_diameters << " must be > 0";
  else if (!(isolation_diameters > 0.0)) bad << "isolation_diameters = " << isolation_diameters << " must be > 0";
  else if (!(slice_thickness_diameters > 0.0))
    bad << "slice_thickness_diameters = " << slice_thickness_diameters << " must be > 0";
  else if (!(front_depth_diameters > 0.0)) bad << "front_depth_diameters = " << front_depth_diameters << " must be > 0";
  else if (!(wall_gap_diameters >= 0.0)) bad << "wall_gap_diameters = " << wall_gap_diameters << " must be >= 0";
  else if (!(front_skip_diameters >= 0.0)) bad << "front_skip_diameters = " << front_skip_diameters << " must be >= 0";
  else if (!(front_bed_depth_diameters > 0.0))
    bad << "front_bed_depth_diameters = " << front_bed_depth_diameters << " must be > 0";
  if (!bad.str().empty()) throw InputError("options", bad.str());
}

const char* to_string(DepthRegion r) {
  switch (r) {
    case DepthRegion::front: return "front";
    case DepthRegion::bulk: return "bulk";
    case DepthRegion::front_bed: return "front_bed";
    case DepthRegion::all: break;
  }
  return "all";
}

DepthRegion parse_depth_region(const std::string& text, const std::string& what) {
  for (DepthRegion r : {DepthRegion::all, DepthRegion::front, DepthRegion::bulk, DepthRegion::front_bed})
    if (text == to_string(r)) return r;
  throw InputError(what, "depth region \"" + text + "\" is not one of \"all\", \"front\", \"bulk\", \"front_bed\"");
}

namespace {

/// The depth range [y0, y1] a region reads of a box of half depth `hd`, for particles of diameter `d`; InputError
/// when the region leaves nothing of the box.
void depth_range(const BandOptions& opt, double hd, double d, const std::string& source, double& y0, double& y1) {
  y0 = -hd;
  y1 = hd;
  if (opt.depth_region == DepthRegion::front) {
    y1 = std::min(hd, -hd + opt.front_depth_diameters * d);
  } else if (opt.depth_region == DepthRegion::bulk) {
    y0 = -hd + opt.wall_gap_diameters * d;
    y1 = hd - opt.wall_gap_diameters * d;
  } else if (opt.depth_region == DepthRegion::front_bed) {
    y0 = -hd + opt.front_skip_diameters * d;
    y1 = std::min(hd, y0 + opt.front_bed_depth_diameters * d);
  }
  if (!(y1 > y0))
    throw InputError(source, "depth region \"" + std::string(to_string(opt.depth_region)) + "\" leaves no depth of a " +
                                 std::to_string(2 * hd) + " m deep box (wall gap " +
                                 std::to_string(opt.wall_gap_diameters) + " diameters of " + std::to_string(d) + " m)");
}

}  // namespace

std::size_t count_outside_apparatus(const Particles& p, const ApparatusGeometry& g) {
  std::size_t n = 0;
  for (const auto& x : p.position_m) n += apparatus_region(g, x) == ApparatusRegion::outside ? 1 : 0;
  return n;
}

void apply_frame_offset(Particles& p, const Eigen::Vector3d& offset_m) {
  if (offset_m.isZero(0.0)) return;
  for (auto& x : p.position_m) x -= offset_m;
}

DrawdownProfiles profiles_from_particles(const Particles& p, const ApparatusGeometry& g, const BandOptions& opt) {
  opt.validate();
  if (p.size() == 0) throw InputError(p.source, "snapshot holds no particles");
  std::vector<double> radii = p.radius_m;
  std::nth_element(radii.begin(), radii.begin() + static_cast<long>(radii.size() / 2), radii.end());
  const double d = 2.0 * radii[radii.size() / 2];
  if (!(d > 0.0)) throw InputError(p.source, "particle radii must be > 0 m");
  const std::vector<char> iso = isolated_flags(p, opt.isolation_diameters * d);
  const double band = opt.band_width_diameters * d, slice = opt.slice_thickness_diameters * d;
  const double nan = std::numeric_limits<double>::quiet_NaN();

  std::vector<Candidate> tops, left, right, heap;
  const double hw = 0.5 * g.upper_width_m, hd = 0.5 * g.upper_depth_m;
  const double lw = 0.5 * g.lower_width_m, ld = 0.5 * g.lower_depth_m;
  double uy0, uy1, ly0, ly1;  // the depth each box's profiles read
  depth_range(opt, hd, d, p.source, uy0, uy1);
  depth_range(opt, ld, d, p.source, ly0, ly1);
  // The bulk and the front bed keep away from the side walls too: adhesion holds a layer on them as well, which a
  // crater fit would otherwise follow up the wall.
  const bool bed_only = opt.depth_region == DepthRegion::bulk || opt.depth_region == DepthRegion::front_bed;
  const double side_gap = bed_only ? opt.wall_gap_diameters * d : 0.0;
  // In the upper box both read the bed: the region's particles connected to its floor.
  std::vector<char> upper_bed;
  if (bed_only) {
    std::vector<char> in_region(p.size(), 0);
    double r_max = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Eigen::Vector3d& x = p.position_m[i];
      in_region[i] = apparatus_region(g, x) == ApparatusRegion::upper_box && x.y() >= uy0 && x.y() <= uy1 &&
                     std::abs(x.x()) <= hw - side_gap;
      r_max = std::max(r_max, p.radius_m[i]);
    }
    upper_bed = connected_to_floor(p, in_region, 2.1 * r_max);
  }
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (iso[i]) continue;
    const Eigen::Vector3d& x = p.position_m[i];
    const double r = p.radius_m[i];
    const ApparatusRegion where = apparatus_region(g, x);
    if (where == ApparatusRegion::upper_box) {
      if (x.y() < uy0 || x.y() > uy1 || std::abs(x.x()) > hw - side_gap) continue;
      if (!upper_bed.empty() && !upper_bed[i]) continue;
      tops.push_back({x.x(), x.y(), x.z() + r});
      if (x.x() < 0.0) left.push_back({x.z(), x.y(), x.x() + r});
      else right.push_back({x.z(), x.y(), -(x.x() - r)});
    } else if (where == ApparatusRegion::lower_box) {
      if (x.y() < ly0 || x.y() > ly1 || std::abs(x.x()) > lw - side_gap) continue;
      heap.push_back({x.x(), x.y(), x.z() + r});
    }
  }
  DrawdownProfiles out;
  out.resolution_m = band;
  out.upper_tops = banded_extreme(tops, -hw, hw, band, uy0, uy1, slice, nan);
  const double top_z = g.upper_height_m;
  for (auto& q : banded_extreme(left, 0.0, top_z, band, uy0, uy1, slice, nan)) out.crater_left.emplace_back(q.y(), q.x());
  for (auto& q : banded_extreme(right, 0.0, top_z, band, uy0, uy1, slice, nan))
    out.crater_right.emplace_back(-q.y(), q.x());
  out.heap = banded_extreme(heap, -lw, lw, band, ly0, ly1, slice, g.lower_floor_z_m());
  return out;
}

}  // namespace dd::postproc
