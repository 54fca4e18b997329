#include "calib/sweep/runner.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "calib/errors.hpp"
#include "calib/sweep/collect.hpp"
#include "solver/core/errors.hpp"
#include "solver/io/safe_file.hpp"

namespace dd::calib {

namespace fs = std::filesystem;

std::string default_solver_path() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("dem-run") : (self.parent_path() / "dem-run").string();
}

namespace {

// --- stopping: SIGINT, SIGTERM and SIGHUP while runs are in progress end the runs too ---
volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void on_stop_signal(int sig) { g_stop_signal = sig; }

/// Catches the stop signals for the lifetime of the object (no SA_RESTART: a blocked waitpid returns EINTR) and
/// restores the previous handlers afterwards.
class StopSignals {
 public:
  StopSignals() {
    g_stop_signal = 0;
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;
    for (std::size_t k = 0; k < kSignals.size(); ++k) sigaction(kSignals[k], &sa, &old_[k]);
  }
  ~StopSignals() {
    for (std::size_t k = 0; k < kSignals.size(); ++k) sigaction(kSignals[k], &old_[k], nullptr);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  static constexpr std::array<int, 3> kSignals = {SIGINT, SIGTERM, SIGHUP};
  std::array<struct sigaction, 3> old_{};
};

/// Ends the runs still going: SIGTERM to each child's process group (dem-run writes its checkpoint and exits), then,
/// after `grace_s`, SIGKILL to what is left; every child is reaped. Throws dd::Interrupted naming the signal.
[[noreturn]] void stop_children(std::map<pid_t, const ManifestRow*>& running, int sig, double grace_s = 60.0) {
  for (const auto& [pid, row] : running) ::kill(-pid, SIGTERM);
  const auto t0 = std::chrono::steady_clock::now();
  while (!running.empty()) {
    int st = 0;
    const pid_t pid = ::waitpid(-1, &st, WNOHANG);
    if (pid > 0) {
      running.erase(pid);
      continue;
    }
    if (pid < 0 && errno != EINTR) break;
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > grace_s) {
      for (const auto& [p, row] : running) ::kill(-p, SIGKILL);
      for (const auto& [p, row] : running) ::waitpid(p, &st, 0);
      running.clear();
      break;
    }
    ::usleep(20000);
  }
  throw dd::Interrupted("stopped by signal " + std::to_string(sig) + " (" + strsignal(sig) +
                 "); the runs in progress were ended (dem-run keeps a checkpoint); run the sweep again to continue");
}

/// File descriptors of the row locks this process holds (a forked child closes the ones of other rows).
std::set<int>& held_locks() {
  static std::set<int> fds;
  return fds;
}

/// DIR/locks/<id>.lock, held with flock while the row's run is in progress (by this process and the dem-run child,
/// which inherits it, so a second runner cannot start the row until the run has ended, even if this one was killed).
class RowLock {
 public:
  RowLock(const Manifest& m, const ManifestRow& row) {
    const fs::path dir = fs::path(m.dir) / "locks";
    std::error_code ec;
    fs::create_directories(dir, ec);
    path_ = (dir / (row.run_id + ".lock")).string();
    fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT, 0644);
    if (fd_ < 0) throw dd::IoError("cannot open the lock file " + path_ + ": " + std::strerror(errno));
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd_);
      fd_ = -1;
      return;
    }
    held_locks().insert(fd_);
  }
  ~RowLock() { release(); }
  RowLock(const RowLock&) = delete;
  RowLock& operator=(const RowLock&) = delete;
  bool locked() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  void release() {
    if (fd_ < 0) return;
    held_locks().erase(fd_);
    ::close(fd_);  // closing the last descriptor of it releases the flock
    fd_ = -1;
  }

 private:
  std::string path_;
  int fd_ = -1;
};

std::vector<std::string> solver_args(const Manifest& m, const ManifestRow& row, const RunOptions& o) {
  std::vector<std::string> a = {o.solver, row.case_path};
  for (const auto& [k, v] : row.set) {
    a.push_back("--set");
    a.push_back(k + "=" + v);
  }
  // --resume: a run ended by a stopped sweep (SIGTERM) left <out>.ckpt; the next sweep continues it from there
  // instead of from t = 0. Without a checkpoint dem-run starts afresh, so the flag is always safe.
  a.insert(a.end(),
           {"--threads", std::to_string(o.threads), "--out", run_file(m.dir, row.run_id), "--quiet", "--resume"});
  return a;
}

/// Forks and execs the solver with stdout/stderr to the run's log and stdin from /dev/null; returns the child pid.
/// The child leads its own process group (stop_children ends it and whatever it started) and gets SIGTERM when this
/// process dies (PR_SET_PDEATHSIG), so a runner killed with -9 leaves no solver running. It keeps `lock_fd`.
pid_t spawn(const Manifest& m, const ManifestRow& row, const RunOptions& o, int lock_fd) {
  const std::string out = run_file(m.dir, row.run_id);
  fs::remove(out + ".part");  // stale partial file of an interrupted run
  fs::remove(fail_file(m.dir, row.run_id));
  fs::create_directories(fs::path(out).parent_path());
  fs::create_directories(fs::path(log_file(m.dir, row.run_id)).parent_path());
  const auto args = solver_args(m, row, o);
  std::vector<char*> argv;
  for (const auto& s : args) argv.push_back(const_cast<char*>(s.c_str()));
  argv.push_back(nullptr);
  const std::string log = log_file(m.dir, row.run_id);
  const pid_t parent = ::getpid();
  const pid_t pid = fork();
  if (pid < 0) throw RunError("fork failed for run " + row.run_id);
  if (pid == 0) {
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) _exit(1);  // the runner died before the line above
    for (int fd : held_locks())
      if (fd != lock_fd) ::close(fd);
    const int in = open("/dev/null", O_RDONLY);
    if (in >= 0) {
      dup2(in, 0);
      close(in);
    }
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
      close(fd);
    }
    execv(argv[0], argv.data());
    std::fprintf(stderr, "cannot execute %s\n", argv[0]);
    _exit(127);
  }
  ::setpgid(pid, pid);  // also here, so the group exists before any stop_children (EACCES after exec: harmless)
  return pid;
}

RowOutcome classify(const Manifest& m, const ManifestRow& row, int wstatus) {
  const bool exited = WIFEXITED(wstatus);
  const int code = exited ? WEXITSTATUS(wstatus) : -1;
  // A run file that does not open (a full disk, a kill at the wrong moment) counts as none.
  const bool have_file = run_file_usable(run_file(m.dir, row.run_id));
  if (exited && code == 0 && have_file) return RowOutcome::ok;
  if (exited && code == 3 && have_file) return RowOutcome::unstable;
  std::ostringstream f;
  if (exited) f << "exit code " << code << (code == 2 ? " (config error)" : code == 0 ? " (no run file)" : "") << "\n";
  else f << "killed by signal " << WTERMSIG(wstatus) << "\n";
  try {
    dd::io::write_file_atomic(fail_file(m.dir, row.run_id), f.str());
  } catch (const dd::IoError& e) {
    throw dd::IoError(std::string("run ") + row.run_id + " failed, and its marker cannot be written: " + e.what());
  }
  return exited && code == 2 ? RowOutcome::config_error : RowOutcome::failed;
}

}  // namespace

RowOutcome run_row(const Manifest& m, const ManifestRow& row, const RunOptions& o) {
  RowLock lock(m, row);
  if (!lock.locked()) return RowOutcome::skipped;  // another runner has it
  if (run_file_usable(run_file(m.dir, row.run_id))) return RowOutcome::skipped;
  StopSignals signals;
  std::map<pid_t, const ManifestRow*> running;
  const pid_t pid = spawn(m, row, o, lock.fd());
  running[pid] = &row;
  int st = 0;
  for (;;) {
    if (g_stop_signal) stop_children(running, g_stop_signal);
    if (::waitpid(pid, &st, 0) == pid) break;
    if (errno != EINTR) throw RunError("waitpid failed for run " + row.run_id);
  }
  return classify(m, row, st);
}

SweepSummary run_sweep(const Manifest& m, const RunOptions& o) {
  SweepSummary s;
  s.total = static_cast<int>(m.rows.size());
  std::vector<const ManifestRow*> todo;
  for (const auto& r : m.rows) {
    if (run_file_usable(run_file(m.dir, r.run_id))) ++s.skipped;
    else todo.push_back(&r);
  }
  if (o.max_runs >= 0 && static_cast<int>(todo.size()) > o.max_runs) {
    s.remaining = static_cast<int>(todo.size()) - o.max_runs;
    todo.resize(o.max_runs);
  }
  StopSignals signals;
  const auto t0 = std::chrono::steady_clock::now();
  std::map<pid_t, const ManifestRow*> running;
  std::map<pid_t, std::unique_ptr<RowLock>> locks;
  size_t next = 0;
  int done = 0;
  while (next < todo.size() || !running.empty()) {
    while (next < todo.size() && static_cast<int>(running.size()) < std::max(1, o.procs)) {
      if (g_stop_signal) stop_children(running, g_stop_signal);
      const ManifestRow& row = *todo[next++];
      auto lock = std::make_unique<RowLock>(m, row);
      if (!lock->locked()) {  // another runner is on this row now
        ++s.busy;
        continue;
      }
      if (run_file_usable(run_file(m.dir, row.run_id))) {  // finished by another runner meanwhile
        ++s.skipped;
        continue;
      }
      const pid_t pid = spawn(m, row, o, lock->fd());
      running[pid] = &row;
      locks[pid] = std::move(lock);
    }
    if (running.empty()) break;
    if (g_stop_signal) stop_children(running, g_stop_signal);
    int st = 0;
    const pid_t pid = waitpid(-1, &st, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      throw RunError("waitpid failed");
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const RowOutcome out = classify(m, *it->second, st);
    running.erase(it);
    locks.erase(pid);
    ++done;
    (out == RowOutcome::ok ? s.ok : out == RowOutcome::unstable ? s.unstable : s.failed)++;
    if (o.progress) {
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double eta = el / done * (static_cast<double>(todo.size()) - done);
      std::fprintf(stderr, "[%d/%d] %d ok, %d unstable, %d failed in this invocation; %d skipped; ETA %.0f s\n",
                   s.skipped + done, s.total, s.ok, s.unstable, s.failed, s.skipped, eta);
    }
  }
  return s;
}

}  // namespace dd::calib
