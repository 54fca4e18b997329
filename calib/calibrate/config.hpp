#pragma once
/// The calibration file of dem-calibrate (TOML; format in docs/calibrate.md "Calibration file"): the parameter
/// field (case keys with ranges and scales), the measurements, the wave plan, the statistical model's settings,
/// the stop rules and the confirmation runs.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "calib/calibrate/gp.hpp"
#include "calib/table/angles_bridge.hpp"
#include "calib/table/measurements.hpp"

namespace dd::calib {

struct CalParameter {
  std::string key;      ///< dotted case key, e.g. "contact.ced_j_m3"
  double lo = 0, hi = 1;  ///< range, unit of the key
  bool log = false;     ///< scaled in log(value): uniform prior and volume in log space
  /// Value of the key at unit coordinate u in [0, 1], and back.
  double value(double u) const;
  double unit(double value) const;
  std::string name() const;  ///< last dotted part: "ced_j_m3"
};

struct CalTie {
  std::string key, same_as;  ///< key takes the value of parameter same_as (e.g. AED = CED)
};

struct CalCheckPoint {
  std::string name;
  std::map<std::string, double> set;  ///< a value for every parameter
};

/// A known truth for `dem-calibrate target`: the point whose runs make a synthetic measurement file.
struct CalTruth {
  bool given = false;
  std::map<std::string, double> set;  ///< a value for every parameter
  std::vector<std::int64_t> seeds = {1001, 1002, 1003};
};

enum class Combine { max, second_max };

struct CalibrationConfig {
  std::string source;            ///< the calibration file (absolute)
  std::string base_case;         ///< absolute path
  std::string measurements_file; ///< absolute path
  std::uint64_t seed = 1;
  std::map<std::string, std::string> fixed;  ///< case key -> value text, set in every run
  std::vector<CalParameter> params;
  std::vector<CalTie> ties;
  std::vector<double> openings;  ///< slot widths, m (default: every opening of the measurement file)
  std::vector<Observable> observables;  ///< emulated where the file uses them (default: all four)
  bool arching = true;       ///< arching state at every opening as a constraint
  double arching_sd = 0.15;  ///< sd floor of the arching indicator, added to its emulator's variance
  int first_points = 20, points = 10, max_waves = 5;
  std::string design = "lhs";  ///< wave 1: "lhs" | "sobol"
  int replicate_points = 2, replicate_later_points = 0;
  std::vector<std::int64_t> replicate_seeds = {101, 102};
  std::string seed_key = "run.seed";
  double cutoff = 3.0;
  Combine combine = Combine::max;
  double band_sigmas = 3.0;  ///< the band half-width is this many sd of measurement + model discrepancy
  double model_rel = 0.0;    ///< further model-discrepancy sd as a fraction of |mean|
  int budget_runs = 150;
  double stop_volume_change = 0.1, stop_variance_ratio = 0.1;
  GpKernel kernel = GpKernel::matern52;
  GpMean mean = GpMean::linear;
  int restarts = 6;
  int candidates = 20000, max_batches = 10, posterior_samples = 2000;
  double credible = 0.9;  ///< mass of the credible region
  std::vector<std::int64_t> confirm_seeds = {1};  ///< seeds of the confirmation runs (empty: none)
  AngleOptions angles;
  std::vector<double> ced_slices;  ///< CED values of the overlap plots (empty: posterior quantiles)
  int raster = 120;
  std::vector<CalCheckPoint> checks;
  CalTruth truth;

  int dim() const { return int(params.size()); }
  /// Runs of a wave of `points` points with `replicates` of them repeated at every replicate seed.
  int wave_runs(int points, int replicates) const;
  int confirm_runs() const { return int(confirm_seeds.size() * openings.size()); }
};

/// Parses and validates a calibration file (every key checked; unknown keys are errors) and its measurement file
/// (`measurements_override` replaces the file's `measurements` key). Throws InputError naming the file, the key and
/// the allowed range.
CalibrationConfig read_calibration(const std::string& path, const std::string& measurements_override = "");

}  // namespace dd::calib
