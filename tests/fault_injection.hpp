#pragma once
// Fault injection shared by the reliability tests of every library (docs/architecture.md, "Reliability").
//
// A full disk without root, a mount or an LD_PRELOAD: RLIMIT_FSIZE. Past the limit, write(2) to a regular file
// writes what fits and then fails (EFBIG; SIGXFSZ is ignored so the call returns instead of killing), exactly the
// path a full filesystem takes through every writer (ours, libhdf5, OpenCV, cairo). The limit holds for root too.
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

namespace dd::test {

/// Lowers this process's file-size limit to `bytes` for the object's lifetime (SIGXFSZ ignored meanwhile).
class FileSizeLimit {
 public:
  explicit FileSizeLimit(std::uint64_t bytes) {
    getrlimit(RLIMIT_FSIZE, &old_);
    old_handler_ = signal(SIGXFSZ, SIG_IGN);
    rlimit r = old_;
    r.rlim_cur = static_cast<rlim_t>(bytes);
    setrlimit(RLIMIT_FSIZE, &r);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &old_);
    signal(SIGXFSZ, old_handler_);
  }
  FileSizeLimit(const FileSizeLimit&) = delete;
  FileSizeLimit& operator=(const FileSizeLimit&) = delete;

 private:
  rlimit old_{};
  sighandler_t old_handler_ = SIG_DFL;
};

/// Runs `command` with /bin/sh, stdout and stderr to `log`, and (when `file_limit_bytes` >= 0) a file-size limit
/// of that many bytes in the child only. Returns the exit code, or 128 + the signal that killed it.
inline int run_shell(const std::string& command, const std::string& log, long long file_limit_bytes = -1) {
  const pid_t pid = fork();
  if (pid == 0) {
    if (file_limit_bytes >= 0) {
      signal(SIGXFSZ, SIG_IGN);  // ignored dispositions survive exec
      rlimit r{};
      getrlimit(RLIMIT_FSIZE, &r);
      r.rlim_cur = static_cast<rlim_t>(file_limit_bytes);
      setrlimit(RLIMIT_FSIZE, &r);
    }
    const std::string full = command + " > '" + log + "' 2>&1";
    execl("/bin/sh", "sh", "-c", full.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  int st = 0;
  waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : (WIFSIGNALED(st) ? 128 + WTERMSIG(st) : -1);
}

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

inline std::size_t line_count(const std::string& text) {
  std::size_t n = 0;
  for (char c : text) n += c == '\n';
  return n;
}

/// Names of the files under `dir` (recursively), relative to it, sorted.
inline std::vector<std::string> files_under(const std::string& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  if (!std::filesystem::exists(dir, ec)) return out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out.push_back(std::filesystem::relative(e.path(), dir).string());
  std::sort(out.begin(), out.end());
  return out;
}

/// `bytes` with `flips` random bits flipped at offsets below `limit` (a damaged copy of a file, seeded).
inline std::string flip_bits(std::string bytes, unsigned seed, int flips, std::size_t limit) {
  std::mt19937 rng(seed);
  limit = std::min(limit, bytes.size());
  for (int k = 0; k < flips && limit > 0; ++k) {
    const std::size_t at = std::uniform_int_distribution<std::size_t>(0, limit - 1)(rng);
    bytes[at] = static_cast<char>(bytes[at] ^ (1 << std::uniform_int_distribution<int>(0, 7)(rng)));
  }
  return bytes;
}

/// Four bit flips that make libhdf5 1.10.8 (Debian 12) segfault on the run file of `dem-angles synth-heap
/// --radius-mm 8` (found by flipping bits at random): the damaged copy of that file's bytes. Another libhdf5 may
/// read it as an error instead; either way no tool may crash on it.
inline std::string hdf5_crasher(std::string bytes) {
  const std::pair<std::size_t, int> flips[] = {{280, 0100}, {476, 020}, {2132, 0100}, {2565, 04}};
  for (const auto& [at, mask] : flips)
    if (at < bytes.size()) bytes[at] = static_cast<char>(bytes[at] ^ mask);
  return bytes;
}

}  // namespace dd::test
