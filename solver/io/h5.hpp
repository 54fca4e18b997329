#pragma once
/// Thin RAII helpers over the HDF5 C API for the toolkit's files.
#include <hdf5.h>

#include <cstdint>
#include <string>
#include <vector>

#include "solver/core/vec.hpp"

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
  /// Closes now (a file: flushes it) and throws IoError if that fails; the destructor's close cannot report.
  void close();
  operator hid_t() const { return id_; }

 private:
  hid_t id_ = -1;
};

/// Creates (truncates) a file; throws IoError naming the path.
Handle create_file(const std::string& path);
/// Opens a file read-only; throws IoError naming the path.
Handle open_file(const std::string& path);
/// Creates a file in memory (the core driver, nothing on disk): writers build their file there and write its
/// image with io::write_file_atomic, so every byte that reaches the disk is checked and libhdf5 never flushes a
/// half-written file (the library crashed at exit after a failed close on a full disk).
Handle create_memory_file();
/// Flushes a file and returns its complete image (the bytes of the file on disk).
std::string file_image(hid_t file);
Handle create_group(hid_t parent, const std::string& name);
Handle open_group(hid_t parent, const std::string& name);
bool exists(hid_t parent, const std::string& path);
/// Whether an object carries the named attribute.
bool has_attr(hid_t obj, const std::string& name);
/// Type class of an attribute (H5T_STRING, H5T_FLOAT, ...); H5T_NO_CLASS if it cannot be opened.
H5T_class_t attr_class(hid_t obj, const std::string& name);
/// Names of a group's members, in name order.
std::vector<std::string> list_group(hid_t group);

void write_attr(hid_t obj, const std::string& name, double value);
void write_attr(hid_t obj, const std::string& name, std::int64_t value);
void write_attr(hid_t obj, const std::string& name, const std::string& value);
double read_attr_double(hid_t obj, const std::string& name);
std::int64_t read_attr_int(hid_t obj, const std::string& name);
/// Variable- or fixed-length, ASCII or UTF-8; fixed-length padding (NUL or space) is dropped.
std::string read_attr_string(hid_t obj, const std::string& name);

void write_dataset(hid_t parent, const std::string& name, const std::vector<double>& v);
void write_dataset(hid_t parent, const std::string& name, const std::vector<std::int64_t>& v);
/// An N x 3 dataset.
void write_dataset(hid_t parent, const std::string& name, const std::vector<Vec3>& v);

/// Extent of a dataset, one entry per dimension (lets callers check a shape before reading).
std::vector<hsize_t> dataset_dims(hid_t parent, const std::string& name);
std::vector<double> read_doubles(hid_t parent, const std::string& name);
std::vector<std::int64_t> read_ints(hid_t parent, const std::string& name);
std::vector<Vec3> read_vec3(hid_t parent, const std::string& name);

}  // namespace dd::h5
