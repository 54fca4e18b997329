#pragma once
/// Thin RAII helpers over the HDF5 C API for the toolkit's files.
#include <hdf5.h>

#include <cstdint>
#include <string>
#include <vector>

#include "core/vec.hpp"

namespace dd::h5 {

/// Owns an HDF5 identifier and closes it with the matching H5*close.
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid_t id) : id_(id) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(o.id_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept;
  ~Handle();
  hid_t get() const { return id_; }
  operator hid_t() const { return id_; }

 private:
  hid_t id_ = -1;
};

/// Creates (truncates) a file; throws IoError naming the path.
Handle create_file(const std::string& path);
/// Opens a file read-only; throws IoError naming the path.
Handle open_file(const std::string& path);
Handle create_group(hid_t parent, const std::string& name);
Handle open_group(hid_t parent, const std::string& name);
bool exists(hid_t parent, const std::string& path);
/// Whether an object carries the named attribute.
bool has_attr(hid_t obj, const std::string& name);

void write_attr(hid_t obj, const std::string& name, double value);
void write_attr(hid_t obj, const std::string& name, std::int64_t value);
void write_attr(hid_t obj, const std::string& name, const std::string& value);
double read_attr_double(hid_t obj, const std::string& name);
std::int64_t read_attr_int(hid_t obj, const std::string& name);
std::string read_attr_string(hid_t obj, const std::string& name);

void write_dataset(hid_t parent, const std::string& name, const std::vector<double>& v);
void write_dataset(hid_t parent, const std::string& name, const std::vector<std::int64_t>& v);
/// An N x 3 dataset.
void write_dataset(hid_t parent, const std::string& name, const std::vector<Vec3>& v);

std::vector<double> read_doubles(hid_t parent, const std::string& name);
std::vector<std::int64_t> read_ints(hid_t parent, const std::string& name);
std::vector<Vec3> read_vec3(hid_t parent, const std::string& name);

}  // namespace dd::h5
