#include "slurm.hpp"

#include <filesystem>
#include <fstream>

#include "errors.hpp"

namespace dd::calib {

namespace fs = std::filesystem;

std::string emit_slurm(const Manifest& m, const SlurmOptions& o) {
  if (m.rows.empty()) throw InputError(m.dir, "manifest has no rows");
  const std::string dir = fs::absolute(m.dir).lexically_normal().string();
  const std::string path = (fs::path(dir) / "sweep.sbatch").string();
  std::ofstream f(path);
  f << "#!/bin/bash\n"
    << "#SBATCH --job-name=" << o.job_name << "\n"
    << "#SBATCH --array=0-" << m.rows.size() - 1 << (o.max_parallel > 0 ? "%" + std::to_string(o.max_parallel) : "") << "\n"
    << "#SBATCH --cpus-per-task=" << o.threads << "\n"
    << "#SBATCH --ntasks=1\n"
    << "#SBATCH --time=" << o.time_limit << "\n"
    << "#SBATCH --output=" << dir << "/logs/slurm-%A_%a.out\n";
  if (!o.partition.empty()) f << "#SBATCH --partition=" << o.partition << "\n";
  f << "# Task i runs manifest row i; a row whose run file exists is skipped (resubmitting is safe).\n"
    << "exec '" << o.sweep_exe << "' run-one '" << dir << "' --index \"$SLURM_ARRAY_TASK_ID\" --threads " << o.threads
    << " --solver '" << o.solver << "'\n";
  if (!f) throw RunError("cannot write " + path);
  f.close();
  fs::permissions(path, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);
  return path;
}

}  // namespace dd::calib
