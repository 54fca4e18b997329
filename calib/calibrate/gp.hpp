#pragma once
/// Gaussian-process emulator (Rasmussen & Williams 2006, "Gaussian Processes for Machine Learning", MIT Press):
/// a regression mean (constant, or linear in the inputs) estimated by generalised least squares with its
/// uncertainty in the predictive variance (universal kriging, R&W section 2.7), an ARD stationary kernel
/// (Matern 5/2 or squared exponential) over the unit cube, and a nugget: the variance of one observation about
/// the latent response (the seed scatter of the DEM runs). Hyperparameters by maximum marginal likelihood
/// (NLopt L-BFGS with the analytic gradient, seeded restarts). Leave-one-out by the closed form of the bordered
/// kriging system (R&W section 5.4.2; Dubrule 1983), identical to refitting without the point at fixed
/// hyperparameters.
#include <Eigen/Dense>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace dd::calib {

enum class GpKernel { matern52, sqexp };
/// Regression basis of the mean: 1, or (1, u_1, ..., u_d). A linear trend leaves the GP only the residual, which
/// keeps its variance honest far from the runs when the response is close to a plane (mass loss against friction).
enum class GpMean { constant, linear };
GpMean parse_gp_mean(const std::string& s);  ///< "constant" | "linear"; throws InputError
const char* to_string(GpMean m);
GpKernel parse_gp_kernel(const std::string& s);  ///< "matern52" | "sqexp"; throws InputError
const char* to_string(GpKernel k);

struct GpHyper {
  std::vector<double> length;  ///< correlation length per input, unit-cube units
  double signal_var = 1;       ///< sigma_f^2: prior variance of the latent response, unit of y squared
  double nugget_var = 0;       ///< tau^2: variance of one observation about the latent response, unit of y squared
};

struct GpFitOptions {
  GpKernel kernel = GpKernel::matern52;
  GpMean mean = GpMean::linear;
  /// Known observation variance (pooled seed scatter of replicate runs); unset: estimated with the others.
  std::optional<double> nugget_var;
  /// Smallest nugget as a fraction of var(y): keeps K well conditioned for deterministic or duplicated data.
  double nugget_floor_rel = 1e-6;
  double length_min = 0.03, length_max = 30;  ///< bounds of the length scales, unit-cube units
  /// Smallest signal variance, unit of y squared (0: 1e-3 var(y)). An indicator fitted to all-equal data would
  /// otherwise claim certainty far from every run.
  double signal_var_min = 0;
  int restarts = 6;                           ///< optimiser starts (the first from a fixed heuristic point)
  int max_evals = 300;                        ///< per start
  std::uint64_t seed = 1;                     ///< of the restart points
};

struct GpPrediction {
  double mean = 0;
  double var = 0;  ///< variance of the latent response (the nugget not included), >= 0
};

struct GpLoo {
  std::vector<double> mean;  ///< prediction of observation i from the others
  std::vector<double> var;   ///< its variance, nugget included (predicting an observation)
  std::vector<double> z;     ///< standardised error (y_i - mean_i) / sqrt(var_i)
};

class Gp {
 public:
  Gp() = default;  ///< empty until fitted
  /// X: n x d inputs in [0,1]^d (one row per observation; repeated rows allowed), y: n values.
  /// Throws InputError for n < 2, mismatched sizes, or non-finite values.
  static Gp fit_fixed(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, GpKernel kernel, const GpHyper& h,
                      GpMean mean = GpMean::constant);
  static Gp fit_ml(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const GpFitOptions& o);

  GpPrediction predict(const Eigen::VectorXd& u) const;
  /// The mean alone at u: one kernel row and no triangular solve, for a caller that evaluates it many times (the
  /// same value as predict(u).mean up to the order of the sums).
  double predict_mean(const Eigen::VectorXd& u) const;
  /// Predictions at the rows of U (m x d); one triangular solve for all rows.
  void predict_many(const Eigen::MatrixXd& U, Eigen::VectorXd& mean, Eigen::VectorXd& var) const;
  GpLoo loo() const;

  const GpHyper& hyper() const { return h_; }
  GpKernel kernel() const { return kernel_; }
  GpMean mean_basis() const { return mean_; }
  double mean_constant() const { return beta_[0]; }
  const Eigen::VectorXd& mean_coefficients() const { return beta_; }  ///< GLS estimate, basis order
  double neg_log_likelihood() const { return nll_; }
  int size() const { return int(y_.size()); }
  int dim() const { return int(X_.cols()); }

 private:
  void factorise();  ///< K, its Cholesky factor, beta, alpha, nll from X_, y_, h_
  Eigen::MatrixXd basis(const Eigen::MatrixXd& U) const;  ///< rows of regression functions at the rows of U

  GpKernel kernel_ = GpKernel::matern52;
  GpMean mean_ = GpMean::constant;
  GpHyper h_;
  Eigen::MatrixXd X_;
  Eigen::VectorXd y_, alpha_, beta_;
  Eigen::MatrixXd kinv_h_;                  ///< K^-1 H
  Eigen::LLT<Eigen::MatrixXd> llt_, hkh_;  ///< of K and of H^T K^-1 H
  double nll_ = 0;
};

/// Kernel value k(a, b) = signal_var * rho(r), r^2 = sum ((a_j - b_j) / length_j)^2.
double gp_kernel(GpKernel k, const GpHyper& h, const Eigen::VectorXd& a, const Eigen::VectorXd& b);

}  // namespace dd::calib
