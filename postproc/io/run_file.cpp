#include "postproc/io/run_file.hpp"

#include <hdf5.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <utility>

#include "postproc/errors.hpp"

namespace dd::postproc {

namespace {

/// Closes an HDF5 handle on scope exit.
class H5Handle {
 public:
  H5Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~H5Handle() {
    if (id_ >= 0) close_(id_);
  }
  H5Handle(const H5Handle&) = delete;
  H5Handle& operator=(const H5Handle&) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

struct Geo {
  const char* key;
  double ApparatusGeometry::*member;
};
const Geo kGeometryKeys[] = {
    {"upper_width_m", &ApparatusGeometry::upper_width_m},   {"upper_depth_m", &ApparatusGeometry::upper_depth_m},
    {"upper_height_m", &ApparatusGeometry::upper_height_m}, {"fill_height_m", &ApparatusGeometry::fill_height_m},
    {"slot_width_m", &ApparatusGeometry::slot_width_m},     {"lower_width_m", &ApparatusGeometry::lower_width_m},
    {"lower_depth_m", &ApparatusGeometry::lower_depth_m},   {"lower_drop_m", &ApparatusGeometry::lower_drop_m},
};

void quiet_hdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

bool has_attr(hid_t obj, const char* name) { return H5Aexists(obj, name) > 0; }

double read_double_attr(hid_t obj, const char* name, const std::string& file, const std::string& where) {
  if (!has_attr(obj, name)) throw InputError(file, "missing attribute " + where + " " + name);
  H5Handle a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  double v = 0;
  if (!a.ok() || H5Aread(a.get(), H5T_NATIVE_DOUBLE, &v) < 0)
    throw InputError(file, "attribute " + where + " " + name + " is not a number");
  return v;
}

std::string read_string_attr(hid_t obj, const char* name, const std::string& file, const std::string& where) {
  if (!has_attr(obj, name)) throw InputError(file, "missing attribute " + where + " " + name);
  H5Handle a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  H5Handle t(H5Aget_type(a.get()), H5Tclose);
  if (!t.ok() || H5Tget_class(t.get()) != H5T_STRING)
    throw InputError(file, "attribute " + where + " " + name + " is not a string");
  if (H5Tis_variable_str(t.get()) > 0) {
    H5Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mem.get(), H5T_VARIABLE);
    H5Tset_cset(mem.get(), H5Tget_cset(t.get()));  // dem-run writes UTF-8; HDF5 does not convert ASCII <-> UTF-8
    char* s = nullptr;
    if (H5Aread(a.get(), mem.get(), &s) < 0) throw InputError(file, "cannot read attribute " + where + " " + name);
    std::string out = s ? s : "";
    H5free_memory(s);
    return out;
  }
  const std::size_t n = H5Tget_size(t.get());
  std::string buf(n, '\0');
  H5Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(mem.get(), n);
  H5Tset_cset(mem.get(), H5Tget_cset(t.get()));
  if (H5Aread(a.get(), mem.get(), buf.data()) < 0)
    throw InputError(file, "cannot read attribute " + where + " " + name);
  return buf.substr(0, buf.find('\0'));
}

std::vector<double> read_doubles(hid_t loc, const std::string& name, std::size_t cols, const std::string& file) {
  if (H5Lexists(loc, name.c_str(), H5P_DEFAULT) <= 0) throw InputError(file, "missing dataset " + name);
  H5Handle d(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Dclose);
  H5Handle s(H5Dget_space(d.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(s.get());
  hsize_t dims[2] = {0, 0};
  H5Sget_simple_extent_dims(s.get(), dims, nullptr);
  const bool shape_ok = cols == 1 ? rank == 1 : (rank == 2 && dims[1] == cols);
  if (!shape_ok) throw InputError(file, "dataset " + name + " has the wrong shape");
  std::vector<double> out(static_cast<std::size_t>(dims[0]) * cols);
  if (!out.empty() && H5Dread(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    throw InputError(file, "cannot read dataset " + name + " (truncated file?)");
  return out;
}

herr_t collect_name(hid_t, const char* name, const H5L_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->push_back(name);
  return 0;
}

H5Handle open_run(const std::string& path) {
  quiet_hdf5();
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw IoError(path, "cannot open run file");
  }
  if (!looks_like_hdf5(path)) throw InputError(path, "not an HDF5 file");
  H5Handle f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!f.ok()) throw InputError(path, "HDF5 file is damaged or truncated");
  return H5Handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
}

std::vector<std::string> snapshot_names(hid_t file, const std::string& path) {
  if (H5Lexists(file, "snapshots", H5P_DEFAULT) <= 0) throw InputError(path, "missing group /snapshots");
  H5Handle g(H5Gopen2(file, "snapshots", H5P_DEFAULT), H5Gclose);
  std::vector<std::string> names;
  H5Literate(g.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr, collect_name, &names);
  return names;
}

// --- writer helpers ---
void write_double_attr(hid_t obj, const char* name, double v) {
  H5Handle s(H5Screate(H5S_SCALAR), H5Sclose);
  H5Handle a(H5Acreate2(obj, name, H5T_NATIVE_DOUBLE, s.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  H5Awrite(a.get(), H5T_NATIVE_DOUBLE, &v);
}
void write_string_attr(hid_t obj, const char* name, const std::string& v) {
  H5Handle s(H5Screate(H5S_SCALAR), H5Sclose);
  H5Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Handle a(H5Acreate2(obj, name, t.get(), s.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  const char* c = v.c_str();
  H5Awrite(a.get(), t.get(), &c);
}
void write_dataset(hid_t loc, const char* name, hid_t type, const void* data, hsize_t n, hsize_t cols) {
  hsize_t dims[2] = {n, cols};
  H5Handle s(H5Screate_simple(cols == 1 ? 1 : 2, dims, nullptr), H5Sclose);
  H5Handle d(H5Dcreate2(loc, name, type, s.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
  if (n > 0) H5Dwrite(d.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
}

}  // namespace

bool looks_like_hdf5(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  return in.gcount() == 8 && std::string(sig, 8) == std::string("\x89HDF\r\n\x1a\n", 8);
}

std::vector<std::pair<std::string, std::string>> list_snapshots(const std::string& path) {
  H5Handle f = open_run(path);
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& n : snapshot_names(f.get(), path)) {
    H5Handle g(H5Gopen2(f.get(), ("snapshots/" + n).c_str(), H5P_DEFAULT), H5Gclose);
    out.emplace_back(n, has_attr(g.get(), "label") ? read_string_attr(g.get(), "label", path, n) : "");
  }
  return out;
}

RunSnapshot read_run_file(const std::string& path, const std::string& snapshot) {
  H5Handle f = open_run(path);
  RunSnapshot out;
  if (H5Lexists(f.get(), "geometry", H5P_DEFAULT) <= 0) throw InputError(path, "missing group /geometry");
  {
    H5Handle g(H5Gopen2(f.get(), "geometry", H5P_DEFAULT), H5Gclose);
    for (const auto& k : kGeometryKeys) out.geometry.*k.member = read_double_attr(g.get(), k.key, path, "/geometry");
  }
  const std::vector<std::string> names = snapshot_names(f.get(), path);
  H5Handle snaps(H5Gopen2(f.get(), "snapshots", H5P_DEFAULT), H5Gclose);
  std::string chosen;
  if (snapshot.empty()) {
    chosen = read_string_attr(snaps.get(), "final", path, "/snapshots");
  } else {
    for (const auto& n : names) {
      if (n == snapshot) chosen = n;
    }
    for (const auto& n : names) {
      if (!chosen.empty()) break;
      H5Handle g(H5Gopen2(snaps.get(), n.c_str(), H5P_DEFAULT), H5Gclose);
      if (has_attr(g.get(), "label") && read_string_attr(g.get(), "label", path, n) == snapshot) chosen = n;
    }
    if (chosen.empty()) throw InputError(path, "no snapshot named or labelled '" + snapshot + "'");
  }
  if (H5Lexists(snaps.get(), chosen.c_str(), H5P_DEFAULT) <= 0)
    throw InputError(path, "snapshot /snapshots/" + chosen + " does not exist");
  H5Handle g(H5Gopen2(snaps.get(), chosen.c_str(), H5P_DEFAULT), H5Gclose);
  const std::string where = "/snapshots/" + chosen;
  out.snapshot_name = chosen;
  if (has_attr(g.get(), "label")) out.snapshot_label = read_string_attr(g.get(), "label", path, where);
  if (has_attr(g.get(), "time_s")) out.time_s = read_double_attr(g.get(), "time_s", path, where);
  const std::vector<double> pos = read_doubles(g.get(), "position_m", 3, path);
  const std::vector<double> rad = read_doubles(g.get(), "radius_m", 1, path);
  if (rad.size() * 3 != pos.size())
    throw InputError(path, where + ": position_m and radius_m hold different particle counts");
  out.particles.source = path + ":" + chosen;
  out.particles.radius_m = rad;
  out.particles.position_m.resize(rad.size());
  for (std::size_t i = 0; i < rad.size(); ++i) out.particles.position_m[i] = {pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]};
  if (H5Lexists(f.get(), "summary", H5P_DEFAULT) > 0) {
    H5Handle s(H5Gopen2(f.get(), "summary", H5P_DEFAULT), H5Gclose);
    if (has_attr(s.get(), "mass_loss_kg")) out.mass_loss_kg = read_double_attr(s.get(), "mass_loss_kg", path, "/summary");
    if (has_attr(s.get(), "flow_state")) out.flow_state = read_string_attr(s.get(), "flow_state", path, "/summary");
  }
  return out;
}

void write_run_file(const std::string& path, const ApparatusGeometry& geometry,
                    const std::vector<RunFileSnapshotOut>& snapshots, double mass_loss_kg,
                    const std::string& flow_state) {
  quiet_hdf5();
  const std::string part = path + ".part";
  {
    H5Handle f(H5Fcreate(part.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    if (!f.ok()) throw IoError(part, "cannot create run file");
    write_string_attr(f.get(), "format", "drawdown-dem-run");
    {
      H5Handle s(H5Screate(H5S_SCALAR), H5Sclose);
      H5Handle a(H5Acreate2(f.get(), "format_version", H5T_NATIVE_INT, s.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
      const int v = 1;
      H5Awrite(a.get(), H5T_NATIVE_INT, &v);
    }
    H5Handle geo(H5Gcreate2(f.get(), "geometry", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    for (const auto& k : kGeometryKeys) write_double_attr(geo.get(), k.key, geometry.*k.member);
    H5Handle snaps(H5Gcreate2(f.get(), "snapshots", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    std::string last;
    for (std::size_t i = 0; i < snapshots.size(); ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "s%03zu", i);
      last = name;
      const auto& s = snapshots[i];
      H5Handle g(H5Gcreate2(snaps.get(), name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
      write_double_attr(g.get(), "time_s", s.time_s);
      write_string_attr(g.get(), "label", s.label);
      const std::size_t n = s.particles.size();
      std::vector<double> pos(3 * n), zeros(3 * n, 0.0);
      std::vector<long long> ids(n);
      for (std::size_t j = 0; j < n; ++j) {
        for (int c = 0; c < 3; ++c) pos[3 * j + c] = s.particles.position_m[j][c];
        ids[j] = static_cast<long long>(j + 1);
      }
      write_dataset(g.get(), "id", H5T_NATIVE_LLONG, ids.data(), n, 1);
      write_dataset(g.get(), "position_m", H5T_NATIVE_DOUBLE, pos.data(), n, 3);
      write_dataset(g.get(), "velocity_m_s", H5T_NATIVE_DOUBLE, zeros.data(), n, 3);
      write_dataset(g.get(), "angular_velocity_rad_s", H5T_NATIVE_DOUBLE, zeros.data(), n, 3);
      write_dataset(g.get(), "radius_m", H5T_NATIVE_DOUBLE, s.particles.radius_m.data(), n, 1);
    }
    write_string_attr(snaps.get(), "final", last);
    H5Handle sum(H5Gcreate2(f.get(), "summary", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    write_double_attr(sum.get(), "mass_loss_kg", mass_loss_kg);
    write_string_attr(sum.get(), "flow_state", flow_state);
    write_string_attr(sum.get(), "status", "ok");
  }
  std::error_code ec;
  std::filesystem::rename(part, path, ec);
  if (ec) throw IoError(path, "cannot rename " + part + ": " + ec.message());
}

}  // namespace dd::postproc
