#pragma once
/// Raw little-endian binary streams for checkpoints (same machine and build; not an exchange format).
#include <cstdint>
#include <istream>
#include <ostream>
#include <string>
#include <type_traits>
#include <vector>

#include "solver/core/errors.hpp"

namespace dd::io {

class BinaryWriter {
 public:
  explicit BinaryWriter(std::ostream& out) : out_(out) {}
  template <class T>
  void put(const T& v) {
    static_assert(std::is_standard_layout_v<T>);  // plain data (Eigen fixed-size vectors included)
    out_.write(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    static_assert(std::is_standard_layout_v<T>);  // plain data (Eigen fixed-size vectors included)
    put<std::uint64_t>(v.size());
    out_.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
  }
  void str(const std::string& s) {
    put<std::uint64_t>(s.size());
    out_.write(s.data(), static_cast<std::streamsize>(s.size()));
  }

 private:
  std::ostream& out_;
};

class BinaryReader {
 public:
  explicit BinaryReader(std::istream& in) : in_(in) {}
  template <class T>
  void get(T& v) {
    static_assert(std::is_standard_layout_v<T>);  // plain data (Eigen fixed-size vectors included)
    in_.read(reinterpret_cast<char*>(&v), sizeof(T));
    if (!in_) throw IoError("checkpoint is truncated");
  }
  template <class T>
  void vec(std::vector<T>& v) {
    std::uint64_t n = 0;
    get(n);
    if (n > (std::uint64_t{1} << 34) / sizeof(T) || n * sizeof(T) > remaining())
      throw IoError("checkpoint is corrupt (array too large)");
    v.resize(n);
    in_.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
    if (!in_) throw IoError("checkpoint is truncated");
  }
  void str(std::string& s) {
    std::uint64_t n = 0;
    get(n);
    if (n > (std::uint64_t{1} << 30) || n > remaining()) throw IoError("checkpoint is corrupt (string too large)");
    s.resize(n);
    in_.read(s.data(), static_cast<std::streamsize>(n));
    if (!in_) throw IoError("checkpoint is truncated");
  }

 private:
  /// Bytes left in a seekable stream (an array cannot be longer), or no limit for one that is not.
  std::uint64_t remaining() {
    const auto pos = in_.tellg();
    if (pos < 0) return ~std::uint64_t{0};
    in_.seekg(0, std::ios::end);
    const auto end = in_.tellg();
    in_.seekg(pos);
    return end < pos ? 0 : static_cast<std::uint64_t>(end - pos);
  }

  std::istream& in_;
};

}  // namespace dd::io
