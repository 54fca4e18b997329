#pragma once
/// dem-calibrate over a folder (docs/calibrate.md): plan, run (waves of dem-sweep folders, resumable, local pool or
/// SLURM array), status and report. Folder layout:
///   DIR/calibration.toml   the calibration file as planned (paths made absolute), DIR/measurements.toml its copy
///   DIR/wave<k>/           a dem-sweep folder: manifest.csv, runs/, logs/, results.csv; analysis.toml once analysed
///   DIR/confirm/           the confirmation runs of the best point (a dem-sweep folder)
///   DIR/result.toml        written when the calibration has stopped and its confirmation runs are in
///   DIR/report/            report.md, report.json and the figures
/// `target CONFIG --out T` runs the file's [truth] at every opening with each truth seed (T is a dem-sweep folder)
/// and writes T/measurements.toml: a synthetic measurement file shaped like the file's `measurements` (template).
#include <Eigen/Dense>
#include <iosfwd>
#include <string>
#include <vector>

#include "calib/calibrate/config.hpp"
#include "calib/calibrate/history.hpp"
#include "calib/calibrate/posterior.hpp"
#include "calib/sweep/manifest.hpp"
#include "calib/sweep/runner.hpp"
#include "calib/sweep/slurm.hpp"

namespace dd::calib {

constexpr const char* kSlotKey = "apparatus.slot_width_m";

/// What one call of dem-calibrate does (the CLI fills it in).
struct CalibrateRequest {
  std::string verb;          ///< plan | run | status | report | target
  std::string dir;           ///< the calibration folder (target: the folder of the truth's runs)
  std::string config;        ///< plan, target: the calibration file
  std::string measurements;  ///< plan, target: replaces the file's `measurements` key (optional)
  std::string check_solver;  ///< plan: `dem-run --check` the first runs' settings with it first (empty: no check)
  RunOptions run;            ///< run, target: solver, -P, -T, --max-runs
  bool slurm = false;        ///< run: each wave as a SLURM array instead of the local pool
  bool submit = false;       ///< run --slurm: `sbatch --wait` each wave's script and go on
  SlurmOptions slurm_options;
  std::string report_dir;    ///< report: output folder (default DIR/report)
  bool plots = true;
};

/// Runs one verb; prints what it did to `out` (`run` that stops with runs still to do, a SLURM array to submit or
/// --max-runs reached, says so and returns normally, as `dem-sweep run --max-runs` does). Throws InputError (bad
/// input), dd::IoError (a file), dd::Interrupted (a stop signal) or RunError (runs).
void calibrate_main(const CalibrateRequest& r, std::ostream& out);

/// A calibration folder read back: its configuration, measurements, targets and runs.
struct CalFolder {
  std::string dir;
  CalibrationConfig config;
  Measurements measurements;
  std::vector<EmTarget> targets;
};
CalFolder load_folder(const std::string& dir);
std::string wave_dir(const std::string& dir, int k);
/// Highest k with DIR/wave<k>/manifest.csv (0 when none).
int planned_waves(const std::string& dir);
/// The runs of waves 1..upto that have a results table (and of DIR/confirm as wave 0 when `confirm`).
std::vector<RunPoint> read_runs(const CalFolder& f, int upto, bool confirm = false);

/// The solver runs of a set of unit points: each at every opening; the first `replicates` points again with every
/// replicate seed.
std::vector<PlannedRun> point_runs(const CalibrationConfig& c, const std::vector<std::vector<double>>& points,
                                   int replicates, const std::vector<std::int64_t>& seeds);

/// The analysis after wave k: emulators of waves 1..k, the NROY sample, the stop decision.
struct WaveAnalysis {
  int wave = 0;
  int runs = 0, ok = 0, unstable = 0, failed = 0;
  NroySample nroy;
  std::vector<double> var_ratios;  ///< per emulator of the wave
  double max_var_ratio = 0;
  double volume_change = 1;        ///< |V_k - V_{k-1}| / V_{k-1} (V_0 = 1)
  std::string stop;                ///< empty: go on; else the rule that stopped it
  int next_points = 0;
};

/// Everything the report shows, computed from the folder (deterministic: the same numbers as `run` used).
struct CalibrationState {
  CalFolder folder;
  std::vector<RunPoint> runs;            ///< waves 1..K
  std::vector<RunPoint> confirm_runs;    ///< DIR/confirm
  std::vector<EmulatorSet> sets;         ///< one per analysed wave
  std::vector<WaveAnalysis> waves;
  Eigen::MatrixXd uniform;               ///< a uniform batch (projections, fallback best point)
  Posterior post;
  bool finished = false;
};
CalibrationState analyse_folder(const std::string& dir);

/// Value texts of a unit point: every parameter and tie (the assignment of a run without opening and seed).
Assignment point_assignment(const CalibrationConfig& c, const std::vector<double>& u);

}  // namespace dd::calib
