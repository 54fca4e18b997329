#pragma once
/// Output that is either complete on disk or absent, and the input checks around it (docs/architecture.md,
/// "Reliability").
/// Every byte goes through write(2) with its result checked, the file is flushed (fsync) and closed with the
/// close checked, and only then renamed to its final name; on any failure the temporary is removed and an
/// IoError names the final path and the reason (e.g. "No space left on device").
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace dd::io {

/// Writes `bytes` to `temp` (created or truncated): every write, the fsync and the close checked. On failure
/// `temp` is removed and IoError names `display` (the final path).
void write_bytes_checked(const std::string& temp, std::string_view bytes, const std::string& display);

/// Renames the finished `temp` onto `path`; on failure removes `temp` and throws IoError naming `path`.
void publish(const std::string& temp, const std::string& path);

/// write_bytes_checked to `path + temp_suffix`, then publish.
void write_file_atomic(const std::string& path, std::string_view bytes, const std::string& temp_suffix = ".part");

/// Several outputs of one command that appear together or not at all: each is written to its temporary when
/// added (a failed write throws at once), and commit() renames them all. If a rename fails, the outputs this
/// commit already published are removed again. Temporaries not committed are removed by the destructor, so an
/// exception anywhere before commit() leaves none of the outputs.
class OutputSet {
 public:
  OutputSet() = default;
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;
  ~OutputSet();

  /// Writes `bytes` to `temp` (default `path + ".part"`) now; renamed onto `path` by commit().
  void add(const std::string& path, std::string_view bytes, std::string temp = "");
  /// A temporary someone else wrote (and checked); renamed onto `path` by commit(), removed if not committed.
  void adopt(const std::string& temp, const std::string& path);
  /// Renames every staged output into place. Throws IoError (nothing of this set left published) on failure.
  void commit();
  /// The final paths staged so far.
  std::vector<std::string> paths() const;

 private:
  std::vector<std::pair<std::string, std::string>> staged_;  ///< (temp, final)
};

/// Whether `a` and `b` name the same file: the same inode when both exist, else the same absolute normalised path.
bool same_file(const std::string& a, const std::string& b);

/// The first of `inputs` that names the same file as `out` (same_file), or "" if none. Empty strings are ignored.
std::string output_clashes(const std::string& out, const std::vector<std::string>& inputs);

/// Reads a whole input file of at most `max_bytes`: IoError if it cannot be opened; ConfigError if it is not a
/// regular file (a device such as /dev/zero, a FIFO, a folder) or larger than `max_bytes`.
std::string read_input_file(const std::string& path, std::uint64_t max_bytes, const std::string& what);

/// Runs `fn` in a forked child process and reports whether it ended without a crash: false when the child was
/// killed by a signal (a segfault inside a third-party reader on a damaged file). Exceptions thrown by `fn` count
/// as survival (the caller repeats the work in its own process and gets them there). Used before handing an
/// untrusted HDF5 file to libhdf5, which can crash on damaged metadata.
bool survives_in_child(const std::function<void()>& fn);

/// 64-bit FNV-1a of `bytes` (checkpoint checksum).
std::uint64_t fnv1a64(std::string_view bytes);

}  // namespace dd::io
