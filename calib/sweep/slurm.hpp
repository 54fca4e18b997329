#pragma once
/// An sbatch array script for a planned sweep: task i runs manifest row i via `dem-sweep run-one`.
#include <string>

#include "calib/sweep/manifest.hpp"

namespace dd::calib {

struct SlurmOptions {
  std::string sweep_exe;  ///< absolute path of dem-sweep
  std::string solver;     ///< absolute path of dem-run
  int threads = 1;        ///< --cpus-per-task and --threads
  int max_parallel = 0;   ///< array throttle %N (0: none)
  std::string partition, time_limit = "04:00:00", job_name = "dd-sweep";
};

/// Writes DIR/sweep.sbatch and returns its path. Submit with `sbatch DIR/sweep.sbatch`. Values of #SBATCH lines
/// (time limit, partition, job name) may hold only the characters SLURM gives them and paths no control
/// characters (InputError otherwise: a newline would add a directive or a command); paths are single-quoted.
std::string emit_slurm(const Manifest& m, const SlurmOptions& o);
/// `s` in single quotes for a POSIX shell (a quote inside becomes '\'').
std::string shell_quote(const std::string& s);

}  // namespace dd::calib
