#include "calib/sweep/slurm.hpp"

#include <cctype>
#include <filesystem>
#include <sstream>

#include "calib/errors.hpp"
#include "solver/core/errors.hpp"
#include "solver/io/safe_file.hpp"

namespace dd::calib {

namespace fs = std::filesystem;

namespace {

/// A value of an #SBATCH line: only the characters `allowed` may appear (no newline, so no extra directive).
void check_directive(const std::string& value, const std::string& what, const std::string& allowed,
                     const std::string& dir) {
  if (value.empty()) throw InputError(dir, what + " is empty");
  for (unsigned char c : value)
    if (allowed.find(static_cast<char>(c)) == std::string::npos && !std::isalnum(c))
      throw InputError(dir, what + " '" + value + "' contains a character not allowed in an #SBATCH value (" +
                                (c < 32 || c == 127 ? "a control character" : std::string("'") + char(c) + "'") + ")");
}

/// A path written into the script: no control characters (a newline would start a new command).
void check_path(const std::string& p, const std::string& what, const std::string& dir) {
  for (unsigned char c : p)
    if (c < 32 || c == 127) throw InputError(dir, what + " contains a control character; use a plain path");
}

}  // namespace

std::string shell_quote(const std::string& s) {
  std::string o = "'";
  for (char c : s) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return o + "'";
}

std::string emit_slurm(const Manifest& m, const SlurmOptions& o) {
  if (m.rows.empty()) throw InputError(m.dir, "manifest has no rows");
  const std::string dir = fs::absolute(m.dir).lexically_normal().string();
  const std::string path = (fs::path(dir) / "sweep.sbatch").string();
  // Every value that goes into the script is checked or quoted: --time $'1:00\n#SBATCH ...' is refused.
  check_directive(o.time_limit, "--time", ":-", m.dir);
  if (!o.partition.empty()) check_directive(o.partition, "--partition", "_.,-", m.dir);
  check_directive(o.job_name, "the job name", "_.-", m.dir);
  check_path(dir, "the sweep folder", m.dir);
  check_path(o.sweep_exe, "the dem-sweep path", m.dir);
  check_path(o.solver, "--solver", m.dir);
  for (unsigned char c : dir)
    if (std::isspace(c)) throw InputError(m.dir, "the sweep folder's absolute path contains white space, which an "
                                                 "#SBATCH --output line cannot hold; move the sweep");
  std::ostringstream f;
  f << "#!/bin/bash\n"
    << "#SBATCH --job-name=" << o.job_name << "\n"
    << "#SBATCH --array=0-" << m.rows.size() - 1 << (o.max_parallel > 0 ? "%" + std::to_string(o.max_parallel) : "") << "\n"
    << "#SBATCH --cpus-per-task=" << o.threads << "\n"
    << "#SBATCH --ntasks=1\n"
    << "#SBATCH --time=" << o.time_limit << "\n"
    << "#SBATCH --output=" << dir << "/logs/slurm-%A_%a.out\n";
  if (!o.partition.empty()) f << "#SBATCH --partition=" << o.partition << "\n";
  f << "# Task i runs manifest row i; a row whose run file exists is skipped (resubmitting is safe).\n"
    << "exec " << shell_quote(o.sweep_exe) << " run-one " << shell_quote(dir)
    << " --index \"$SLURM_ARRAY_TASK_ID\" --threads " << o.threads << " --solver " << shell_quote(o.solver) << "\n";
  dd::io::write_file_atomic(path, f.str());
  fs::permissions(path, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);
  return path;
}

}  // namespace dd::calib
