#pragma once
/// History matching in waves (Craig et al. 1997; Vernon, Goldstein & Bower 2010, Bayesian Analysis 5(4)): one
/// emulator per observable and opening, the implausibility of a parameter point against the measurements,
/// the not-ruled-out-yet (NROY) space as the intersection over waves, its volume by uniform sampling, and the
/// next wave's points spread over it. Parameters live in the unit cube (calibrate/config.hpp CalParameter).
#include <Eigen/Dense>
#include <cstdint>
#include <string>
#include <vector>

#include "calib/calibrate/config.hpp"
#include "calib/calibrate/gp.hpp"
#include "calib/table/measurements.hpp"
#include "calib/table/results_table.hpp"

namespace dd::calib {

/// One emulated quantity: an observable at an opening, or the arching indicator (1 = arching) there.
struct EmTarget {
  double slot_width_m = 0;
  bool arching = false;
  Observable observable = Observable::mass_loss;  ///< when !arching
  double z = 0;            ///< measured mean (arching: 1 if the experiment arched, else 0)
  double half_width = 0;   ///< band half-width of the measurement file (arching: 0.5)
  double var_meas = 0;     ///< measurement variance of the mean
  double var_model = 0;    ///< model discrepancy variance
  std::string name() const;  ///< "mass_loss_kg@0.12", "arching@0.09"
};

/// Targets of a calibration: every used target of the measurement file at the calibrated openings whose
/// observable is in the config, then (if on) the arching state at every calibrated opening. Variances:
///   var_meas = rep_std^2 / reps (0 without rep_std);
///   var_model = max(0, (half_width / band_sigmas)^2 - var_meas) + (model_rel * |mean|)^2,
/// so that the band is band_sigmas standard deviations of measurement + model error together.
std::vector<EmTarget> calibration_targets(const CalibrationConfig& c, const Measurements& m);

/// One solver run as the emulators see it.
struct RunPoint {
  int wave = 0;             ///< 1, 2, ...; 0 = confirmation
  std::string run_id;
  std::string point_id;     ///< the parameter point (replicates of one point share it)
  std::vector<double> u;    ///< unit coordinates of the parameters
  double slot_width_m = 0;
  RunRecord record;
};

/// Value of a target in a run: the observable (angles: mean of the sides) or the arching indicator; NaN when
/// the run is not ok or the value is not finite (masked).
double target_value(const RunPoint& r, const EmTarget& t);

/// Pooled within-point variance of a target over replicate groups (points run with several seeds) and its
/// degrees of freedom sum(n_g - 1).
void pooled_seed_variance(const std::vector<RunPoint>& runs, const EmTarget& t, double& var, int& dof);

struct Emulator {
  EmTarget target;
  Gp gp;
  double var_seed = 0;  ///< the nugget: pooled seed scatter, or estimated when replicates give < 2 dof
  int seed_dof = 0;
  int n_train = 0;
  GpLoo loo;
  double loo_rms = 0;       ///< RMS of y_i - LOO mean, unit of the observable
  double loo_cover2 = 0;    ///< fraction of |z_i| <= 2 (nominal 0.954)
  double loo_max_z = 0;     ///< max |z_i|
  std::vector<double> y;    ///< training values (for the diagnostics plot)
};

/// The emulators fitted after a wave, on the runs of that wave and all earlier ones.
struct EmulatorSet {
  int wave = 0;
  std::vector<Emulator> ems;
  std::vector<std::string> skipped;  ///< targets without enough data ("name: reason")
};

/// Fits one emulator per target on the runs with wave in [1, upto_wave]. Throws RunError if a target has fewer
/// than 3 usable runs (with the target's name).
EmulatorSet fit_emulators(const std::vector<EmTarget>& targets, const std::vector<RunPoint>& runs, int upto_wave,
                          const CalibrationConfig& c);

/// Implausibility of target t given an emulator prediction (mean, var of the latent response):
///   I = |z - mean| / sqrt(var + var_seed + var_meas + var_model);
/// arching targets are one-sided about 0.5 with var_meas = arching_sd^2.
double implausibility(const Emulator& e, double mean, double var, double arching_sd);

/// Per-target implausibilities (rows of U x targets) and the combined value (max or second max over targets).
void implausibility_many(const EmulatorSet& s, const Eigen::MatrixXd& U, const CalibrationConfig& c,
                         Eigen::MatrixXd* per_target, Eigen::VectorXd& combined);

/// Combined implausibility over the waves' emulator sets: max over waves; rows already above the cut-off skip the
/// later waves (their value is then a lower bound, still above the cut-off).
Eigen::VectorXd nroy_implausibility(const std::vector<EmulatorSet>& waves, const Eigen::MatrixXd& U,
                                    const CalibrationConfig& c);

struct NroySample {
  Eigen::MatrixXd points;  ///< NROY points, unit coordinates (rows)
  long drawn = 0, kept = 0;
  double fraction() const { return drawn ? double(kept) / double(drawn) : 0.0; }
};

/// Uniform batches of `c.candidates` points, kept where not ruled out by any wave, until `want` points are kept or
/// `c.max_batches` batches are drawn. Deterministic in `seed`.
NroySample sample_nroy(const std::vector<EmulatorSet>& waves, const CalibrationConfig& c, long want,
                       std::uint64_t seed);

/// Greedy maximin: `n` rows of `pool`, each farthest from the existing points and those chosen before.
std::vector<std::vector<double>> spread_points(const Eigen::MatrixXd& pool,
                                               const std::vector<std::vector<double>>& existing, int n);

/// Mean over NROY points of var_emulator / (var_seed + var_meas + var_model), per emulator; the stop rule compares
/// the largest against stop.emulator_variance_ratio.
std::vector<double> variance_ratios(const EmulatorSet& s, const Eigen::MatrixXd& nroy, const CalibrationConfig& c);

}  // namespace dd::calib
