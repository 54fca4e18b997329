#include "postproc/io/run_file.hpp"

#include <hdf5.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <utility>

#include "postproc/errors.hpp"
#include "postproc/io/atomic_write.hpp"
#include "solver/core/errors.hpp"
#include "solver/io/h5.hpp"
#include "solver/io/safe_file.hpp"

namespace dd::postproc {

namespace {

using h5::Handle;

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

// The error stack is per thread (thread-safe HDF5), so dd::h5 silencing it at start-up covers only the main thread.
void quiet_hdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

// dd::h5 throws dd::IoError; a run file that opens but reads wrong is bad input: InputError naming file and object.

double read_double_attr(hid_t obj, const char* name, const std::string& file, const std::string& where) {
  if (!h5::has_attr(obj, name)) throw InputError(file, "missing attribute " + where + " " + name);
  try {
    return h5::read_attr_double(obj, name);
  } catch (const dd::IoError&) {
    throw InputError(file, "attribute " + where + " " + name + " is not a number");
  }
}

std::string read_string_attr(hid_t obj, const char* name, const std::string& file, const std::string& where) {
  if (!h5::has_attr(obj, name)) throw InputError(file, "missing attribute " + where + " " + name);
  if (h5::attr_class(obj, name) != H5T_STRING)
    throw InputError(file, "attribute " + where + " " + name + " is not a string");
  try {
    return h5::read_attr_string(obj, name);
  } catch (const dd::IoError&) {
    throw InputError(file, "cannot read attribute " + where + " " + name);
  }
}

/// A dataset of `cols` columns (1: a plain vector); checked before reading, so that a read failure means damage.
void check_shape(hid_t loc, const std::string& name, std::size_t cols, const std::string& file) {
  if (!h5::exists(loc, name)) throw InputError(file, "missing dataset " + name);
  bool shape_ok = false;
  try {
    const std::vector<hsize_t> dims = h5::dataset_dims(loc, name);
    shape_ok = cols == 1 ? dims.size() == 1 : (dims.size() == 2 && dims[1] == cols);
  } catch (const dd::IoError&) {
    // a link to a group, or a damaged object header: not the dataset expected either
  }
  if (!shape_ok) throw InputError(file, "dataset " + name + " has the wrong shape");
}

InputError unreadable(const std::string& file, const std::string& name) {
  return InputError(file, "cannot read dataset " + name + " (truncated file?)");
}

std::vector<double> read_doubles(hid_t loc, const std::string& name, const std::string& file) {
  check_shape(loc, name, 1, file);
  try {
    return h5::read_doubles(loc, name);
  } catch (const dd::IoError&) {
    throw unreadable(file, name);
  }
}

std::vector<Vec3> read_vec3(hid_t loc, const std::string& name, const std::string& file) {
  check_shape(loc, name, 3, file);
  try {
    return h5::read_vec3(loc, name);
  } catch (const dd::IoError&) {
    throw unreadable(file, name);
  }
}

/// Opens a group whose link the caller found; one that will not open as a group is damage.
Handle open_group(hid_t loc, const std::string& name, const std::string& file, const std::string& where) {
  try {
    return h5::open_group(loc, name);
  } catch (const dd::IoError&) {
    throw InputError(file, "cannot open group " + where);
  }
}

Handle open_run(const std::string& path) {
  quiet_hdf5();
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw IoError(path, "cannot open run file");
  }
  if (!looks_like_hdf5(path)) throw InputError(path, "not an HDF5 file");
  try {
    return h5::open_file(path);
  } catch (const dd::IoError&) {
    throw InputError(path, "HDF5 file is damaged or truncated");
  }
}

Handle open_snapshots(hid_t file, const std::string& path) {
  if (!h5::exists(file, "snapshots")) throw InputError(path, "missing group /snapshots");
  return open_group(file, "snapshots", path, "/snapshots");
}

std::vector<std::string> snapshot_names(hid_t snaps, const std::string& path) {
  try {
    return h5::list_group(snaps);
  } catch (const dd::IoError&) {
    throw InputError(path, "cannot list group /snapshots");
  }
}

// --- writer helpers: raw API, not dd::h5::write_attr, to keep ASCII strings (tests cover the reader's ASCII path;
// the solver's files cover UTF-8) ---
void write_double_attr(hid_t obj, const char* name, double v) {
  Handle s(H5Screate(H5S_SCALAR));
  Handle a(H5Acreate2(obj, name, H5T_NATIVE_DOUBLE, s.get(), H5P_DEFAULT, H5P_DEFAULT));
  H5Awrite(a.get(), H5T_NATIVE_DOUBLE, &v);
}
void write_string_attr(hid_t obj, const char* name, const std::string& v) {
  Handle s(H5Screate(H5S_SCALAR));
  Handle t(H5Tcopy(H5T_C_S1));
  H5Tset_size(t.get(), H5T_VARIABLE);
  Handle a(H5Acreate2(obj, name, t.get(), s.get(), H5P_DEFAULT, H5P_DEFAULT));
  const char* c = v.c_str();
  H5Awrite(a.get(), t.get(), &c);
}
void write_dataset(hid_t loc, const char* name, hid_t type, const void* data, hsize_t n, hsize_t cols) {
  hsize_t dims[2] = {n, cols};
  Handle s(H5Screate_simple(cols == 1 ? 1 : 2, dims, nullptr));
  Handle d(H5Dcreate2(loc, name, type, s.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  if (n > 0) H5Dwrite(d.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
}

}  // namespace

bool looks_like_hdf5(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  return in.gcount() == 8 && std::string(sig, 8) == std::string("\x89HDF\r\n\x1a\n", 8);
}

namespace {

/// libhdf5 can crash on damaged metadata (a flipped bit): the read runs once in a child process first, so a damaged
/// file gives an InputError, and --keep-going skips it, instead of a crash.
void check_survives(const std::string& path, const std::function<void()>& read) {
  if (!dd::io::survives_in_child(read))
    throw InputError(path, "HDF5 file is damaged (the HDF5 library crashed reading it)");
}

RunSnapshot read_run_file_in_process(const std::string& path, const std::string& snapshot);
std::vector<std::pair<std::string, std::string>> list_snapshots_in_process(const std::string& path);

}  // namespace

RunSnapshot read_run_file(const std::string& path, const std::string& snapshot) {
  open_run(path);  // missing, not HDF5: the plain errors
  check_survives(path, [&] { (void)read_run_file_in_process(path, snapshot); });
  return read_run_file_in_process(path, snapshot);
}

std::vector<std::pair<std::string, std::string>> list_snapshots(const std::string& path) {
  open_run(path);
  check_survives(path, [&] { (void)list_snapshots_in_process(path); });
  return list_snapshots_in_process(path);
}

namespace {

RunSnapshot read_run_file_in_process(const std::string& path, const std::string& snapshot) {
  const Handle f = open_run(path);
  RunSnapshot out;
  if (!h5::exists(f, "geometry")) throw InputError(path, "missing group /geometry");
  {
    const Handle g = open_group(f, "geometry", path, "/geometry");
    for (const auto& k : kGeometryKeys) {
      out.geometry.*k.member = read_double_attr(g, k.key, path, "/geometry");
      if (!std::isfinite(out.geometry.*k.member))
        throw InputError(path, std::string("attribute /geometry ") + k.key + " is not a finite number");
    }
  }
  const Handle snaps = open_snapshots(f, path);
  std::string chosen;
  if (snapshot.empty()) {
    chosen = read_string_attr(snaps, "final", path, "/snapshots");
  } else {
    const std::vector<std::string> names = snapshot_names(snaps, path);
    for (const auto& n : names) {
      if (n == snapshot) chosen = n;
    }
    for (const auto& n : names) {
      if (!chosen.empty()) break;
      const Handle g = open_group(snaps, n, path, "/snapshots/" + n);
      if (h5::has_attr(g, "label") && read_string_attr(g, "label", path, n) == snapshot) chosen = n;
    }
    if (chosen.empty()) throw InputError(path, "no snapshot named or labelled '" + snapshot + "'");
  }
  const std::string where = "/snapshots/" + chosen;
  if (!h5::exists(snaps, chosen)) throw InputError(path, "snapshot " + where + " does not exist");
  const Handle g = open_group(snaps, chosen, path, where);
  out.snapshot_name = chosen;
  if (h5::has_attr(g, "label")) out.snapshot_label = read_string_attr(g, "label", path, where);
  if (h5::has_attr(g, "time_s")) out.time_s = read_double_attr(g, "time_s", path, where);
  std::vector<Vec3> pos = read_vec3(g, "position_m", path);
  std::vector<double> rad = read_doubles(g, "radius_m", path);
  if (rad.size() != pos.size())
    throw InputError(path, where + ": position_m and radius_m hold different particle counts");
  for (std::size_t i = 0; i < pos.size(); ++i) {
    if (!pos[i].allFinite())
      throw InputError(path, where + "/position_m: particle " + std::to_string(i) +
                                 " has a position that is not a finite number");
    if (!(rad[i] > 0) || !std::isfinite(rad[i]))
      throw InputError(path, where + "/radius_m: particle " + std::to_string(i) +
                                 " has a radius that is not a finite number > 0");
  }
  if (!std::isfinite(out.time_s)) throw InputError(path, where + ": time_s is not a finite number");
  out.particles.source = path + ":" + chosen;
  out.particles.radius_m = std::move(rad);
  out.particles.position_m = std::move(pos);
  if (h5::exists(f, "summary")) {
    const Handle s = open_group(f, "summary", path, "/summary");
    if (h5::has_attr(s, "mass_loss_kg")) out.mass_loss_kg = read_double_attr(s, "mass_loss_kg", path, "/summary");
    if (h5::has_attr(s, "flow_state")) out.flow_state = read_string_attr(s, "flow_state", path, "/summary");
  }
  return out;
}

std::vector<std::pair<std::string, std::string>> list_snapshots_in_process(const std::string& path) {
  const Handle f = open_run(path);
  const Handle snaps = open_snapshots(f, path);
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& n : snapshot_names(snaps, path)) {
    const Handle g = open_group(snaps, n, path, "/snapshots/" + n);
    out.emplace_back(n, h5::has_attr(g, "label") ? read_string_attr(g, "label", path, n) : "");
  }
  return out;
}

}  // namespace

void write_run_file(const std::string& path, const ApparatusGeometry& geometry,
                    const std::vector<RunFileSnapshotOut>& snapshots, double mass_loss_kg,
                    const std::string& flow_state) {
  write_text_atomic(path, run_file_bytes(geometry, snapshots, mass_loss_kg, flow_state));
}

std::string run_file_bytes(const ApparatusGeometry& geometry, const std::vector<RunFileSnapshotOut>& snapshots,
                           double mass_loss_kg, const std::string& flow_state) {
  quiet_hdf5();
  std::string image;
  try {
    // Built in memory and written by the checked writer (solver/io/safe_file.hpp).
    Handle f = h5::create_memory_file();
    write_string_attr(f.get(), "format", "drawdown-dem-run");
    {
      Handle s(H5Screate(H5S_SCALAR));
      Handle a(H5Acreate2(f.get(), "format_version", H5T_NATIVE_INT, s.get(), H5P_DEFAULT, H5P_DEFAULT));
      const int v = 1;
      H5Awrite(a.get(), H5T_NATIVE_INT, &v);
    }
    Handle geo(H5Gcreate2(f.get(), "geometry", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
    for (const auto& k : kGeometryKeys) write_double_attr(geo.get(), k.key, geometry.*k.member);
    Handle snaps(H5Gcreate2(f.get(), "snapshots", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
    std::string last;
    for (std::size_t i = 0; i < snapshots.size(); ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "s%03zu", i);
      last = name;
      const auto& s = snapshots[i];
      Handle g(H5Gcreate2(snaps.get(), name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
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
    Handle sum(H5Gcreate2(f.get(), "summary", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
    write_double_attr(sum.get(), "mass_loss_kg", mass_loss_kg);
    write_string_attr(sum.get(), "flow_state", flow_state);
    write_string_attr(sum.get(), "status", "ok");
    sum = Handle();
    snaps = Handle();
    geo = Handle();
    image = h5::file_image(f);
  } catch (const dd::IoError& e) {
    throw IoError("<run file>", e.what());
  }
  return image;
}

}  // namespace dd::postproc
