#pragma once
/// The answers of a calibration from its last emulators: a posterior over the unit cube (uniform prior, log-uniform
/// on log axes; Gaussian likelihood with the emulator, seed, measurement and model variances; a probit factor for
/// each arching constraint), importance-weighted samples of it on the NROY set, the best point (maximum
/// likelihood, refined with NLopt BOBYQA), the credible region, and which directions the data do not constrain.
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "calib/calibrate/history.hpp"

namespace dd::calib {

/// log likelihood of the measurements at unit point u under the emulators (up to a constant):
///   sum_k -1/2 [(z_k - m_k)^2 / V_k + log V_k] + sum_arching log Phi(+-(m - 0.5) / sd).
double log_likelihood(const EmulatorSet& s, const Eigen::VectorXd& u, const CalibrationConfig& c);
Eigen::VectorXd log_likelihood_many(const EmulatorSet& s, const Eigen::MatrixXd& U, const CalibrationConfig& c);

struct PrincipalAxis {
  std::vector<double> direction;  ///< unit vector in unit-cube coordinates
  double sd = 0;                  ///< posterior sd along it, unit-cube units
  double ratio = 0;               ///< sd / prior sd (1/sqrt(12)): near 1 = not constrained by the data
};

struct Posterior {
  Eigen::MatrixXd samples;  ///< NROY points (unit coordinates)
  Eigen::VectorXd weight;   ///< normalised importance weights
  Eigen::VectorXd loglik;
  double ess = 0;           ///< effective sample size (sum w)^2 / sum w^2
  std::vector<double> best_u;
  double best_loglik = 0;
  bool best_in_nroy = false;
  double best_implausibility = 0;
  double credible_loglik = 0;  ///< log likelihood level of the credible region (mass c.credible)
  std::vector<double> mean_u, q_lo_u, q_mid_u, q_hi_u;  ///< weighted mean and quantiles (1-c)/2, 1/2, (1+c)/2
  std::vector<PrincipalAxis> axes;       ///< of the weighted posterior sample, largest sd first
  std::vector<PrincipalAxis> nroy_axes;  ///< of the unweighted NROY sample
};

/// Posterior from the last wave's emulators on an NROY sample (all waves). With an empty NROY sample the best
/// point is sought over `fallback` (e.g. a uniform batch) and the sample statistics are empty.
Posterior posterior(const std::vector<EmulatorSet>& waves, const NroySample& nroy, const Eigen::MatrixXd& fallback,
                    const CalibrationConfig& c);

/// Whether unit point u lies in the credible region: in NROY and log likelihood >= the region's level.
bool in_credible_region(const Posterior& p, const std::vector<EmulatorSet>& waves, const Eigen::VectorXd& u,
                        const CalibrationConfig& c);

/// Principal axes of a weighted point set (weights summing to 1), largest spread first.
std::vector<PrincipalAxis> principal_axes(const Eigen::MatrixXd& X, const Eigen::VectorXd& w);

}  // namespace dd::calib
