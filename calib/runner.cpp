#include "runner.hpp"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

#include "errors.hpp"

namespace dd::calib {

namespace fs = std::filesystem;

std::string default_solver_path() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("dem-run") : (self.parent_path() / "dem-run").string();
}

namespace {

std::vector<std::string> solver_args(const Manifest& m, const ManifestRow& row, const RunOptions& o) {
  std::vector<std::string> a = {o.solver, row.case_path};
  for (const auto& [k, v] : row.set) {
    a.push_back("--set");
    a.push_back(k + "=" + v);
  }
  a.insert(a.end(), {"--threads", std::to_string(o.threads), "--out", run_file(m.dir, row.run_id), "--quiet"});
  return a;
}

/// Forks and execs the solver with stdout/stderr to the run's log; returns the child pid.
pid_t spawn(const Manifest& m, const ManifestRow& row, const RunOptions& o) {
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
  const pid_t pid = fork();
  if (pid < 0) throw RunError("fork failed for run " + row.run_id);
  if (pid == 0) {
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
  return pid;
}

RowOutcome classify(const Manifest& m, const ManifestRow& row, int wstatus) {
  const bool exited = WIFEXITED(wstatus);
  const int code = exited ? WEXITSTATUS(wstatus) : -1;
  const bool have_file = fs::exists(run_file(m.dir, row.run_id));
  if (exited && code == 0 && have_file) return RowOutcome::ok;
  if (exited && code == 3 && have_file) return RowOutcome::unstable;
  std::ofstream f(fail_file(m.dir, row.run_id));
  if (exited) f << "exit code " << code << (code == 2 ? " (config error)" : code == 0 ? " (no run file)" : "") << "\n";
  else f << "killed by signal " << WTERMSIG(wstatus) << "\n";
  return exited && code == 2 ? RowOutcome::config_error : RowOutcome::failed;
}

}  // namespace

RowOutcome run_row(const Manifest& m, const ManifestRow& row, const RunOptions& o) {
  const pid_t pid = spawn(m, row, o);
  int st = 0;
  if (waitpid(pid, &st, 0) < 0) throw RunError("waitpid failed for run " + row.run_id);
  return classify(m, row, st);
}

SweepSummary run_sweep(const Manifest& m, const RunOptions& o) {
  SweepSummary s;
  s.total = static_cast<int>(m.rows.size());
  std::vector<const ManifestRow*> todo;
  for (const auto& r : m.rows) {
    if (fs::exists(run_file(m.dir, r.run_id))) ++s.skipped;
    else todo.push_back(&r);
  }
  if (o.max_runs >= 0 && static_cast<int>(todo.size()) > o.max_runs) {
    s.remaining = static_cast<int>(todo.size()) - o.max_runs;
    todo.resize(o.max_runs);
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::map<pid_t, const ManifestRow*> running;
  size_t next = 0;
  int done = 0;
  while (next < todo.size() || !running.empty()) {
    while (next < todo.size() && static_cast<int>(running.size()) < std::max(1, o.procs)) {
      running[spawn(m, *todo[next], o)] = todo[next];
      ++next;
    }
    int st = 0;
    const pid_t pid = waitpid(-1, &st, 0);
    if (pid < 0) throw RunError("waitpid failed");
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const RowOutcome out = classify(m, *it->second, st);
    running.erase(it);
    ++done;
    (out == RowOutcome::ok ? s.ok : out == RowOutcome::unstable ? s.unstable : s.failed)++;
    if (o.progress) {
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double eta = el / done * (static_cast<double>(todo.size()) - done);
      std::fprintf(stderr, "[%d/%d] %d ok, %d unstable, %d failed this session; %d skipped; ETA %.0f s\n",
                   s.skipped + done, s.total, s.ok, s.unstable, s.failed, s.skipped, eta);
    }
  }
  return s;
}

}  // namespace dd::calib
