#include "solver/io/run_file.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "solver/core/errors.hpp"
#include "solver/io/h5.hpp"
#include "solver/io/safe_file.hpp"
#include "solver/sim/insertion.hpp"

#ifndef DD_VERSION
#define DD_VERSION "unknown"
#endif

namespace dd::io {
namespace {

std::string join_lines(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += x + "\n";
  return s;
}

void write_geometry(hid_t file, const ApparatusGeometry& a) {
  auto g = h5::create_group(file, "geometry");
  h5::write_attr(g, "upper_width_m", a.upper_width_m);
  h5::write_attr(g, "upper_depth_m", a.upper_depth_m);
  h5::write_attr(g, "upper_height_m", a.upper_height_m);
  h5::write_attr(g, "fill_height_m", a.fill_height_m);
  h5::write_attr(g, "slot_width_m", a.slot_width_m);
  h5::write_attr(g, "lower_width_m", a.lower_width_m);
  h5::write_attr(g, "lower_depth_m", a.lower_depth_m);
  h5::write_attr(g, "lower_drop_m", a.lower_drop_m);
}

void write_case(hid_t file, const CaseConfig& c) {
  auto g = h5::create_group(file, "case");
  h5::write_attr(g, "toml", c.resolved_toml);
  h5::write_attr(g, "source_path", c.source_path);
  h5::write_attr(g, "overrides", join_lines(c.overrides));
}

}  // namespace

void write_run_file(const std::string& path, const CaseConfig& c, const RunResult& r) {
  io::write_file_atomic(path, run_file_image(c, r));
}

std::string run_file_image(const CaseConfig& c, const RunResult& r) {
  {
    auto f = h5::create_memory_file();
    h5::write_attr(f, "format", std::string("drawdown-dem-run"));
    h5::write_attr(f, "format_version", std::int64_t{1});
    write_case(f, c);
    write_geometry(f, c.apparatus);
    {
      auto m = h5::create_group(f, "metadata");
      h5::write_attr(m, "version", std::string(DD_VERSION));
      h5::write_attr(m, "threads", std::int64_t{r.threads});
      h5::write_attr(m, "steps", r.steps);
      h5::write_attr(m, "dt_s", r.dt_s);
      h5::write_attr(m, "rayleigh_time_s", r.rayleigh_time_s);
      h5::write_attr(m, "rayleigh_fraction", r.rayleigh_fraction);
      h5::write_attr(m, "wall_time_s", r.wall_time_s);
      h5::write_attr(m, "loop_time_s", r.loop_time_s);
      h5::write_attr(m, "seed", static_cast<std::int64_t>(c.seed));
      h5::write_attr(m, "flap_open_time_s", r.flap_open_time_s);
      h5::write_attr(m, "end_time_s", r.end_time_s);
      h5::write_attr(m, "particle_count", r.particle_count);
      h5::write_attr(m, "settled", std::int64_t{r.settled ? 1 : 0});
      h5::write_attr(m, "settled_bed_height_m", r.settled_bed_height_m);
      h5::write_attr(m, "fill_compaction", c.fill.compaction);
      h5::write_attr(m, "fill_compaction_time_s", r.compaction_time_s);
      h5::write_attr(m, "fill_compaction_steps", r.compaction_steps);
      h5::write_attr(m, "fill_compaction_calm", std::int64_t{r.compaction_calm ? 1 : 0});
      h5::write_attr(m, "max_rotational_ke_settled_j", r.max_rotational_ke_settled_j);
      h5::write_attr(m, "resumed_from", r.resumed_from_time_s);
    }
    {
      auto lc = h5::create_group(f, "loadcell");
      h5::write_dataset(lc, "time_s", r.loadcell.time_s);
      h5::write_dataset(lc, "mass_upper_kg", r.loadcell.mass_upper_kg);
      h5::write_dataset(lc, "mass_lower_kg", r.loadcell.mass_lower_kg);
      h5::write_dataset(lc, "force_upper_n", r.loadcell.force_upper_n);
    }
    {
      auto sg = h5::create_group(f, "snapshots");
      std::string last;
      for (std::size_t k = 0; k < r.snapshots.size(); ++k) {
        const auto& s = r.snapshots[k];
        char name[32];
        std::snprintf(name, sizeof name, "s%03zu", k);
        auto g = h5::create_group(sg, name);
        h5::write_attr(g, "time_s", s.time_s);
        h5::write_attr(g, "label", s.label);
        h5::write_dataset(g, "id", s.id);
        h5::write_dataset(g, "position_m", s.x);
        h5::write_dataset(g, "velocity_m_s", s.v);
        h5::write_dataset(g, "angular_velocity_rad_s", s.w);
        h5::write_dataset(g, "radius_m", s.radius);
        last = name;
      }
      h5::write_attr(sg, "final", last);
    }
    {
      auto s = h5::create_group(f, "summary");
      h5::write_attr(s, "mass_initial_kg", r.mass_initial_kg);
      h5::write_attr(s, "mass_loss_kg", r.mass_loss_kg);
      h5::write_attr(s, "mass_lower_kg", r.mass_lower_kg);
      h5::write_attr(s, "flow_state", std::string(r.status != "ok" ? "unknown" : (r.arching ? "arching" : "flow")));
      h5::write_attr(s, "status", r.status);
      h5::write_attr(s, "stop_reason", r.stop_reason);
      h5::write_attr(s, "discharge_ended_time_s", r.discharge_ended_time_s);
      h5::write_attr(s, "discharge_ended_wall_s", r.discharge_ended_wall_s);
      h5::write_attr(s, "message", r.message);
    }
    std::string image = h5::file_image(f);
    f.close();
    return image;
  }
}

void write_packing(const std::string& path, const CaseConfig& c, const Particles& p, double fill_top_z_m) {
  io::write_file_atomic(path, packing_image(c, p, fill_top_z_m));
}

std::string packing_image(const CaseConfig& c, const Particles& p, double fill_top_z_m) {
  {
    auto f = h5::create_memory_file();
    h5::write_attr(f, "format", std::string("drawdown-dem-packing"));
    h5::write_attr(f, "format_version", std::int64_t{1});
    h5::write_attr(f, "fill_top_z_m", fill_top_z_m);
    h5::write_attr(f, "source_case", c.resolved_toml);
    write_geometry(f, c.apparatus);
    h5::write_dataset(f, "id", p.id);
    h5::write_dataset(f, "position_m", p.x);
    h5::write_dataset(f, "radius_m", p.radius);
    std::string image = h5::file_image(f);
    f.close();
    return image;
  }
}

namespace {

Packing read_packing_in_process(const std::string& path, const CaseConfig& c) {
  auto f = h5::open_file(path);
  if (!h5::exists(f, "position_m") || !h5::exists(f, "radius_m") || !h5::exists(f, "id"))
    throw IoError(path + ": not a packing file (needs datasets id, position_m, radius_m)");
  const auto id = h5::read_ints(f, "id");
  const auto x = h5::read_vec3(f, "position_m");
  const auto r = h5::read_doubles(f, "radius_m");
  if (id.size() != x.size() || r.size() != x.size() || x.empty())
    throw IoError(path + ": packing datasets are empty or of different lengths");
  const double rmin = min_radius(c.particles), rmax = max_radius(c.particles);
  const auto& a = c.apparatus;
  Packing out;
  if (!h5::has_attr(f, "fill_top_z_m")) throw IoError(path + ": not a packing file (no attribute fill_top_z_m)");
  out.fill_top_z_m = h5::read_attr_double(f, "fill_top_z_m");
  if (!std::isfinite(out.fill_top_z_m)) throw ConfigError(path + ": fill_top_z_m is not a finite number");
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!x[i].allFinite() || !std::isfinite(r[i]))
      throw ConfigError(path + ": particle " + std::to_string(id[i]) +
                        " has a position or radius that is not a finite number");
    if (r[i] < rmin * (1 - 1e-9) || r[i] > rmax * (1 + 1e-9))
      throw ConfigError(path + ": particle " + std::to_string(id[i]) + " has radius " + std::to_string(r[i]) +
                        " m outside the case's distribution [" + std::to_string(rmin) + ", " + std::to_string(rmax) + "] m");
    if (std::abs(x[i].x()) > a.upper_width_m / 2 || std::abs(x[i].y()) > a.upper_depth_m / 2 || x[i].z() < 0)
      throw ConfigError(path + ": particle " + std::to_string(id[i]) + " lies outside the upper box of the case");
    out.particles.add(id[i], x[i], r[i], c.particles.density_kg_m3);
  }
  return out;
}

}  // namespace

Packing read_packing(const std::string& path, const CaseConfig& c) {
  // libhdf5 can crash on damaged metadata: the file is read once in a child process first.
  if (!survives_in_child([&] { (void)read_packing_in_process(path, c); }))
    throw IoError(path + ": packing file is damaged (the HDF5 library crashed reading it)");
  try {
    return read_packing_in_process(path, c);
  } catch (const IoError& e) {
    const std::string what = e.what();
    throw IoError(what.rfind(path, 0) == 0 ? what : path + ": " + what);
  }
}

void write_vtp(const std::string& path, const Snapshot& s) {
  std::ostringstream o;
  o.precision(9);
  const std::size_t n = s.x.size();
  o << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
    << "<PolyData><Piece NumberOfPoints=\"" << n << "\" NumberOfVerts=\"0\" NumberOfLines=\"0\" "
    << "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" "
    << "format=\"ascii\">\n";
  for (const auto& p : s.x) o << p.x() << ' ' << p.y() << ' ' << p.z() << '\n';
  o << "</DataArray></Points>\n<PointData Scalars=\"radius\">\n"
    << "<DataArray type=\"Float64\" Name=\"radius\" format=\"ascii\">\n";
  for (double r : s.radius) o << r << '\n';
  o << "</DataArray>\n<DataArray type=\"Int64\" Name=\"id\" format=\"ascii\">\n";
  for (auto i : s.id) o << i << '\n';
  o << "</DataArray>\n<DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const auto& v : s.v) o << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
  o << "</DataArray>\n<DataArray type=\"Float64\" Name=\"angular_velocity\" NumberOfComponents=\"3\" "
       "format=\"ascii\">\n";
  for (const auto& w : s.w) o << w.x() << ' ' << w.y() << ' ' << w.z() << '\n';
  o << "</DataArray>\n</PointData>\n</Piece></PolyData></VTKFile>\n";
  write_file_atomic(path, o.str());
}

void write_pvd(const std::string& path, const std::vector<std::string>& files, const std::vector<double>& times) {
  std::ostringstream o;
  o << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n";
  for (std::size_t k = 0; k < files.size(); ++k)
    o << "<DataSet timestep=\"" << times[k] << "\" file=\"" << files[k] << "\"/>\n";
  o << "</Collection>\n</VTKFile>\n";
  write_file_atomic(path, o.str());
}

}  // namespace dd::io
