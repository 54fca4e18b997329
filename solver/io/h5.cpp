#include "solver/io/h5.hpp"

#include <unistd.h>

#include <atomic>

#include "solver/core/errors.hpp"

namespace dd::h5 {
namespace {

void check(herr_t status, const std::string& what) {
  if (status < 0) throw IoError("HDF5: " + what + " failed");
}
hid_t checked(hid_t id, const std::string& what) {
  if (id < 0) throw IoError("HDF5: " + what + " failed");
  return id;
}

void close_any(hid_t id) {
  switch (H5Iget_type(id)) {
    case H5I_FILE: H5Fclose(id); break;
    case H5I_GROUP: H5Gclose(id); break;
    case H5I_DATASET: H5Dclose(id); break;
    case H5I_DATASPACE: H5Sclose(id); break;
    case H5I_ATTR: H5Aclose(id); break;
    case H5I_DATATYPE: H5Tclose(id); break;
    case H5I_GENPROP_LST: H5Pclose(id); break;
    default: break;
  }
}

struct Silence {  // HDF5 prints its own error stack by default; we throw instead.
  Silence() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }
};
const Silence silence;

void write_raw(hid_t parent, const std::string& name, hid_t type, const void* data, std::size_t rows, std::size_t cols) {
  hsize_t dims[2] = {rows, cols};
  Handle space(checked(H5Screate_simple(cols == 1 ? 1 : 2, dims, nullptr), "dataspace " + name));
  Handle set(checked(H5Dcreate2(parent, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                     "create dataset " + name));
  if (rows > 0) check(H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write dataset " + name);
}

std::size_t read_dims(hid_t set, const std::string& name, std::size_t want_cols) {
  Handle space(checked(H5Dget_space(set), "dataspace of " + name));
  const int rank = H5Sget_simple_extent_ndims(space);
  hsize_t dims[2] = {0, 1};
  if (rank < 1 || rank > 2) throw IoError("HDF5: dataset " + name + " has rank " + std::to_string(rank));
  H5Sget_simple_extent_dims(space, dims, nullptr);
  const std::size_t cols = rank == 2 ? dims[1] : 1;
  if (cols != want_cols)
    throw IoError("HDF5: dataset " + name + " has " + std::to_string(cols) + " columns, expected " +
                  std::to_string(want_cols));
  return dims[0];
}

}  // namespace

Handle& Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    if (id_ >= 0) close_any(id_);
    id_ = o.id_;
    o.id_ = -1;
  }
  return *this;
}

void Handle::close() {
  if (id_ < 0) return;
  const hid_t id = id_;
  id_ = -1;
  herr_t status = 0;
  switch (H5Iget_type(id)) {
    case H5I_FILE: status = H5Fclose(id); break;
    default: close_any(id); break;
  }
  check(status, "close");
}

Handle::~Handle() {
  if (id_ >= 0) close_any(id_);
}

Handle create_file(const std::string& path) {
  const hid_t id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (id < 0) throw IoError(path + ": cannot create HDF5 file");
  return Handle(id);
}

Handle open_file(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // the error stack is per thread: silence it on this one too
  const hid_t id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (id < 0) throw IoError(path + ": cannot open as HDF5 file");
  return Handle(id);
}

Handle create_memory_file() {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  // Names must differ between files open at once (the core driver compares open files by name).
  static std::atomic<unsigned> counter{0};
  const std::string name = "dd-memory-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ".h5";
  Handle fapl(checked(H5Pcreate(H5P_FILE_ACCESS), "file access properties"));
  check(H5Pset_fapl_core(fapl, 1 << 20, 0), "core driver");
  const hid_t id = H5Fcreate(name.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  if (id < 0) throw IoError("HDF5: cannot create a file in memory");
  return Handle(id);
}

std::string file_image(hid_t file) {
  check(H5Fflush(file, H5F_SCOPE_GLOBAL), "flush");
  const ssize_t n = H5Fget_file_image(file, nullptr, 0);
  if (n < 0) throw IoError("HDF5: size of the file image failed");
  std::string bytes(static_cast<std::size_t>(n), '\0');
  if (H5Fget_file_image(file, bytes.data(), bytes.size()) != n) throw IoError("HDF5: file image failed");
  return bytes;
}

Handle create_group(hid_t parent, const std::string& name) {
  return Handle(checked(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "create group " + name));
}

Handle open_group(hid_t parent, const std::string& name) {
  return Handle(checked(H5Gopen2(parent, name.c_str(), H5P_DEFAULT), "open group " + name));
}

bool exists(hid_t parent, const std::string& path) {
  return H5Lexists(parent, path.c_str(), H5P_DEFAULT) > 0;
}

bool has_attr(hid_t obj, const std::string& name) { return H5Aexists(obj, name.c_str()) > 0; }

H5T_class_t attr_class(hid_t obj, const std::string& name) {
  if (!has_attr(obj, name)) return H5T_NO_CLASS;
  Handle a(H5Aopen(obj, name.c_str(), H5P_DEFAULT));
  Handle type(a.get() < 0 ? -1 : H5Aget_type(a));
  return type.get() < 0 ? H5T_NO_CLASS : H5Tget_class(type);
}

std::vector<std::string> list_group(hid_t group) {
  std::vector<std::string> names;
  const auto collect = [](hid_t, const char* name, const H5L_info_t*, void* out) -> herr_t {
    static_cast<std::vector<std::string>*>(out)->push_back(name);
    return 0;
  };
  check(H5Literate(group, H5_INDEX_NAME, H5_ITER_INC, nullptr, collect, &names), "list group");
  return names;
}

void write_attr(hid_t obj, const std::string& name, double value) {
  Handle space(checked(H5Screate(H5S_SCALAR), "dataspace"));
  Handle a(checked(H5Acreate2(obj, name.c_str(), H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT), "attribute " + name));
  check(H5Awrite(a, H5T_NATIVE_DOUBLE, &value), "write attribute " + name);
}

void write_attr(hid_t obj, const std::string& name, std::int64_t value) {
  Handle space(checked(H5Screate(H5S_SCALAR), "dataspace"));
  Handle a(checked(H5Acreate2(obj, name.c_str(), H5T_NATIVE_INT64, space, H5P_DEFAULT, H5P_DEFAULT), "attribute " + name));
  check(H5Awrite(a, H5T_NATIVE_INT64, &value), "write attribute " + name);
}

void write_attr(hid_t obj, const std::string& name, const std::string& value) {
  // Variable-length UTF-8 strings: h5py reads them as str.
  Handle type(checked(H5Tcopy(H5T_C_S1), "string type"));
  check(H5Tset_size(type, H5T_VARIABLE), "string size");
  check(H5Tset_cset(type, H5T_CSET_UTF8), "string charset");
  Handle space(checked(H5Screate(H5S_SCALAR), "dataspace"));
  Handle a(checked(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), "attribute " + name));
  const char* p = value.c_str();
  check(H5Awrite(a, type, &p), "write attribute " + name);
}

double read_attr_double(hid_t obj, const std::string& name) {
  Handle a(checked(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "open attribute " + name));
  double v = 0;
  check(H5Aread(a, H5T_NATIVE_DOUBLE, &v), "read attribute " + name);
  return v;
}

std::int64_t read_attr_int(hid_t obj, const std::string& name) {
  Handle a(checked(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "open attribute " + name));
  std::int64_t v = 0;
  check(H5Aread(a, H5T_NATIVE_INT64, &v), "read attribute " + name);
  return v;
}

std::string read_attr_string(hid_t obj, const std::string& name) {
  Handle a(checked(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "open attribute " + name));
  Handle type(checked(H5Aget_type(a), "type of " + name));
  if (H5Tget_class(type) != H5T_STRING) throw IoError("HDF5: attribute " + name + " is not a string");
  if (H5Tis_variable_str(type) > 0) {
    Handle mem(checked(H5Tcopy(H5T_C_S1), "string type"));
    H5Tset_size(mem, H5T_VARIABLE);
    H5Tset_cset(mem, H5Tget_cset(type));
    char* p = nullptr;
    check(H5Aread(a, mem, &p), "read attribute " + name);
    std::string s = p ? p : "";
    H5free_memory(p);
    return s;
  }
  // Read into a NUL-terminated type one byte longer: HDF5 then strips NUL or space padding without cutting off
  // the last character of a string that fills its width (h5py writes those NUL-padded).
  const std::size_t n = H5Tget_size(type);
  Handle mem(checked(H5Tcopy(H5T_C_S1), "string type"));
  H5Tset_size(mem, n + 1);
  H5Tset_cset(mem, H5Tget_cset(type));  // HDF5 does not convert between ASCII and UTF-8
  std::string s(n + 1, '\0');
  check(H5Aread(a, mem, s.data()), "read attribute " + name);
  if (const auto end = s.find('\0'); end != std::string::npos) s.resize(end);
  return s;
}

void write_dataset(hid_t parent, const std::string& name, const std::vector<double>& v) {
  write_raw(parent, name, H5T_NATIVE_DOUBLE, v.data(), v.size(), 1);
}
void write_dataset(hid_t parent, const std::string& name, const std::vector<std::int64_t>& v) {
  write_raw(parent, name, H5T_NATIVE_INT64, v.data(), v.size(), 1);
}
void write_dataset(hid_t parent, const std::string& name, const std::vector<Vec3>& v) {
  std::vector<double> flat(3 * v.size());
  for (std::size_t i = 0; i < v.size(); ++i)
    for (int k = 0; k < 3; ++k) flat[3 * i + k] = v[i][k];
  write_raw(parent, name, H5T_NATIVE_DOUBLE, flat.data(), v.size(), 3);
}

std::vector<hsize_t> dataset_dims(hid_t parent, const std::string& name) {
  Handle set(checked(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), "open dataset " + name));
  Handle space(checked(H5Dget_space(set), "dataspace of " + name));
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 0) throw IoError("HDF5: rank of dataset " + name + " failed");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0) check(H5Sget_simple_extent_dims(space, dims.data(), nullptr), "extent of " + name);
  return dims;
}

std::vector<double> read_doubles(hid_t parent, const std::string& name) {
  Handle set(checked(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), "open dataset " + name));
  std::vector<double> v(read_dims(set, name, 1));
  if (!v.empty()) check(H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "read " + name);
  return v;
}

std::vector<std::int64_t> read_ints(hid_t parent, const std::string& name) {
  Handle set(checked(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), "open dataset " + name));
  std::vector<std::int64_t> v(read_dims(set, name, 1));
  if (!v.empty()) check(H5Dread(set, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "read " + name);
  return v;
}

std::vector<Vec3> read_vec3(hid_t parent, const std::string& name) {
  Handle set(checked(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), "open dataset " + name));
  const std::size_t n = read_dims(set, name, 3);
  std::vector<double> flat(3 * n);
  if (n) check(H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, flat.data()), "read " + name);
  std::vector<Vec3> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = Vec3(flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]);
  return v;
}

}  // namespace dd::h5
