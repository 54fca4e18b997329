#include "solver/io/safe_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "solver/core/errors.hpp"

namespace dd::io {
namespace fs = std::filesystem;

namespace {

std::string reason(int err) { return std::strerror(err); }

void remove_quietly(const std::string& p) {
  std::error_code ec;
  fs::remove(p, ec);
}

/// Makes a rename durable: fsync of the folder that holds `path` (best effort; some filesystems refuse it).
void sync_parent(const std::string& path) {
  fs::path dir = fs::path(path).parent_path();
  if (dir.empty()) dir = ".";
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  (void)::fsync(fd);
  ::close(fd);
}

}  // namespace

void write_bytes_checked(const std::string& temp, std::string_view bytes, const std::string& display) {
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw IoError(display + ": cannot create " + temp + ": " + reason(errno));
  std::size_t done = 0;
  int err = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      err = errno;
      break;
    }
    if (n == 0) {
      err = ENOSPC;
      break;
    }
    done += static_cast<std::size_t>(n);
  }
  // fsync: the data is on disk before the rename publishes it. EINVAL: a file that cannot be synced (a device).
  if (err == 0 && ::fsync(fd) != 0 && errno != EINVAL && errno != EROFS) err = errno;
  if (::close(fd) != 0 && err == 0) err = errno;
  if (err != 0) {
    remove_quietly(temp);
    throw IoError(display + ": write failed: " + reason(err));
  }
}

void publish(const std::string& temp, const std::string& path) {
  if (::rename(temp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    remove_quietly(temp);
    throw IoError(path + ": cannot rename the finished file into place: " + reason(err));
  }
  sync_parent(path);
}

void write_file_atomic(const std::string& path, std::string_view bytes, const std::string& temp_suffix) {
  const std::string temp = path + temp_suffix;
  write_bytes_checked(temp, bytes, path);
  publish(temp, path);
}

OutputSet::~OutputSet() {
  for (const auto& [temp, path] : staged_) remove_quietly(temp);
}

void OutputSet::add(const std::string& path, std::string_view bytes, std::string temp) {
  if (temp.empty()) temp = path + ".part";
  write_bytes_checked(temp, bytes, path);
  staged_.emplace_back(temp, path);
}

void OutputSet::adopt(const std::string& temp, const std::string& path) { staged_.emplace_back(temp, path); }

void OutputSet::commit() {
  std::vector<std::string> done;
  for (std::size_t k = 0; k < staged_.size(); ++k) {
    const auto& [temp, path] = staged_[k];
    if (::rename(temp.c_str(), path.c_str()) != 0) {
      const int err = errno;
      for (const auto& p : done) remove_quietly(p);
      throw IoError(path + ": cannot rename the finished file into place: " + reason(err) +
                    (done.empty() ? "" : " (the other outputs of this command were removed again)"));
    }
    done.push_back(path);
  }
  for (const auto& p : done) sync_parent(p);
  staged_.clear();
}

std::vector<std::string> OutputSet::paths() const {
  std::vector<std::string> v;
  for (const auto& s : staged_) v.push_back(s.second);
  return v;
}

bool same_file(const std::string& a, const std::string& b) {
  if (a.empty() || b.empty()) return false;
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) {
    const bool eq = fs::equivalent(a, b, ec);
    if (!ec) return eq;
  }
  const fs::path pa = fs::weakly_canonical(fs::absolute(a, ec), ec);
  const fs::path pb = fs::weakly_canonical(fs::absolute(b, ec), ec);
  return pa.lexically_normal() == pb.lexically_normal();
}

std::string output_clashes(const std::string& out, const std::vector<std::string>& inputs) {
  for (const auto& in : inputs)
    if (same_file(out, in)) return in;
  return "";
}

std::string read_input_file(const std::string& path, std::uint64_t max_bytes, const std::string& what) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw IoError(path + ": cannot open " + what + ": " + reason(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw ConfigError(path + ": " + what + " is not a regular file");
  }
  if (static_cast<std::uint64_t>(st.st_size) > max_bytes) {
    ::close(fd);
    throw ConfigError(path + ": " + what + " is " + std::to_string(st.st_size) + " bytes, more than the " +
                      std::to_string(max_bytes) + " allowed");
  }
  std::string out(static_cast<std::size_t>(st.st_size), '\0');
  std::size_t done = 0;
  while (done < out.size()) {
    const ssize_t n = ::read(fd, out.data() + done, out.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      ::close(fd);
      throw IoError(path + ": cannot read " + what + ": " + reason(err));
    }
    if (n == 0) break;  // shrank while read
    done += static_cast<std::size_t>(n);
  }
  ::close(fd);
  out.resize(done);
  return out;
}

bool survives_in_child(const std::function<void()>& fn) {
  const pid_t pid = ::fork();
  if (pid < 0) return true;  // cannot check; the caller reads in its own process as before
  if (pid == 0) {
    try {
      fn();
    } catch (...) {
    }
    ::_exit(0);
  }
  int st = 0;
  while (::waitpid(pid, &st, 0) < 0) {
    if (errno != EINTR) return true;
  }
  return !WIFSIGNALED(st);
}

std::uint64_t fnv1a64(std::string_view bytes) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace dd::io
