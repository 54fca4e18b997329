#include "calib/calibrate/gp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <random>

#include "calib/errors.hpp"

namespace dd::calib {

GpKernel parse_gp_kernel(const std::string& s) {
  if (s == "matern52") return GpKernel::matern52;
  if (s == "sqexp") return GpKernel::sqexp;
  throw InputError("", "kernel '" + s + "' is not matern52|sqexp");
}

const char* to_string(GpKernel k) { return k == GpKernel::sqexp ? "sqexp" : "matern52"; }

GpMean parse_gp_mean(const std::string& s) {
  if (s == "constant") return GpMean::constant;
  if (s == "linear") return GpMean::linear;
  throw InputError("", "mean '" + s + "' is not constant|linear");
}

const char* to_string(GpMean m) { return m == GpMean::linear ? "linear" : "constant"; }

namespace {

constexpr double kSqrt5 = 2.23606797749979;

/// rho(r) and the factor g with d rho / d log(length_j) = g * (delta_j / length_j)^2.
void correlation(GpKernel k, double r2, double& rho, double& g) {
  if (k == GpKernel::sqexp) {
    rho = std::exp(-0.5 * r2);
    g = rho;
    return;
  }
  const double r = std::sqrt(r2), e = std::exp(-kSqrt5 * r);
  rho = (1 + kSqrt5 * r + 5.0 / 3.0 * r2) * e;
  g = 5.0 / 3.0 * (1 + kSqrt5 * r) * e;
}

double scaled_r2(const GpHyper& h, const double* a, const double* b, int d, int stride_a, int stride_b) {
  double r2 = 0;
  for (int j = 0; j < d; ++j) {
    const double t = (a[j * stride_a] - b[j * stride_b]) / h.length[j];
    r2 += t * t;
  }
  return r2;
}

Eigen::MatrixXd kernel_matrix(GpKernel k, const GpHyper& h, const Eigen::MatrixXd& X) {
  const int n = int(X.rows()), d = int(X.cols());
  Eigen::MatrixXd K(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j <= i; ++j) {
      double rho, g;
      correlation(k, scaled_r2(h, &X(i, 0), &X(j, 0), d, int(X.outerStride()), int(X.outerStride())), rho, g);
      K(i, j) = K(j, i) = h.signal_var * rho;
    }
  K.diagonal().array() += h.nugget_var;
  return K;
}

Eigen::MatrixXd basis_of(GpMean m, const Eigen::MatrixXd& U) {
  Eigen::MatrixXd H(U.rows(), m == GpMean::linear ? U.cols() + 1 : 1);
  H.col(0).setOnes();
  if (m == GpMean::linear) H.rightCols(U.cols()) = U;
  return H;
}

/// GLS fit of the mean: beta = (H^T K^-1 H)^-1 H^T K^-1 y. Returns false when H^T K^-1 H is singular.
bool gls(const Eigen::LLT<Eigen::MatrixXd>& llt, const Eigen::MatrixXd& H, const Eigen::VectorXd& y,
         Eigen::MatrixXd& kinv_h, Eigen::LLT<Eigen::MatrixXd>& hkh, Eigen::VectorXd& beta) {
  kinv_h = llt.solve(H);
  hkh.compute(H.transpose() * kinv_h);
  if (hkh.info() != Eigen::Success) return false;
  beta = hkh.solve(kinv_h.transpose() * y);
  return true;
}

void check_data(const Eigen::MatrixXd& X, const Eigen::VectorXd& y) {
  if (X.rows() != y.size()) throw InputError("", "GP: inputs and values differ in count");
  if (y.size() < 2) throw InputError("", "GP: needs at least 2 observations");
  if (!X.allFinite() || !y.allFinite()) throw InputError("", "GP: non-finite input or value");
}

}  // namespace

double gp_kernel(GpKernel k, const GpHyper& h, const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  double rho, g;
  correlation(k, scaled_r2(h, a.data(), b.data(), int(a.size()), 1, 1), rho, g);
  return h.signal_var * rho;
}

void Gp::factorise() {
  const int n = int(y_.size());
  Eigen::MatrixXd K = kernel_matrix(kernel_, h_, X_);
  // Jitter only when the factorisation fails: duplicated inputs with a tiny nugget.
  for (double jitter = 1e-10 * h_.signal_var; ; jitter *= 100) {
    llt_.compute(K);
    if (llt_.info() == Eigen::Success) break;
    if (jitter > 1e-2 * h_.signal_var) throw RunError("GP: kernel matrix not positive definite");
    K.diagonal().array() += jitter;
  }
  const Eigen::MatrixXd H = basis(X_);
  if (!gls(llt_, H, y_, kinv_h_, hkh_, beta_)) throw InputError("", "GP: the runs do not determine the mean's trend");
  const Eigen::VectorXd r = y_ - H * beta_;
  alpha_ = llt_.solve(r);
  const double logdet = 2 * llt_.matrixLLT().diagonal().array().log().sum();
  nll_ = 0.5 * r.dot(alpha_) + 0.5 * logdet + 0.5 * n * std::log(2 * M_PI);
}

Eigen::MatrixXd Gp::basis(const Eigen::MatrixXd& U) const { return basis_of(mean_, U); }

Gp Gp::fit_fixed(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, GpKernel kernel, const GpHyper& h, GpMean mean) {
  check_data(X, y);
  if (int(h.length.size()) != X.cols()) throw InputError("", "GP: one length scale per input needed");
  Gp gp;
  gp.kernel_ = kernel;
  gp.mean_ = mean;
  gp.h_ = h;
  gp.X_ = X;
  gp.y_ = y;
  gp.factorise();
  return gp;
}

namespace {

/// Negative log marginal likelihood and its gradient in p = (log length_j, log signal_var[, log nugget_var]).
struct MlProblem {
  const Eigen::MatrixXd* X;
  const Eigen::VectorXd* y;
  GpKernel kernel;
  Eigen::MatrixXd H;  ///< regression basis at the inputs
  std::optional<double> fixed_nugget;
  double nugget_floor;
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> best_p;

  GpHyper hyper(const std::vector<double>& p) const {
    const int d = int(X->cols());
    GpHyper h;
    for (int j = 0; j < d; ++j) h.length.push_back(std::exp(p[j]));
    h.signal_var = std::exp(p[d]);
    h.nugget_var = fixed_nugget ? std::max(*fixed_nugget, nugget_floor) : std::exp(p[d + 1]);
    // Replicates are repeated rows of X: a nugget below 1e-8 of the signal variance leaves K singular in doubles.
    h.nugget_var = std::max(h.nugget_var, 1e-8 * h.signal_var);
    return h;
  }

  double eval(const std::vector<double>& p, std::vector<double>& grad) {
    const int n = int(X->rows()), d = int(X->cols());
    const GpHyper h = hyper(p);
    Eigen::MatrixXd K = kernel_matrix(kernel, h, *X);
    Eigen::LLT<Eigen::MatrixXd> llt(K);
    if (llt.info() != Eigen::Success) {
      std::fill(grad.begin(), grad.end(), 0.0);
      return 1e100;  // outside the usable region: L-BFGS backtracks
    }
    Eigen::MatrixXd kinv_h;
    Eigen::LLT<Eigen::MatrixXd> hkh;
    Eigen::VectorXd beta;
    if (!gls(llt, H, *y, kinv_h, hkh, beta)) {
      std::fill(grad.begin(), grad.end(), 0.0);
      return 1e100;
    }
    const Eigen::VectorXd r = *y - H * beta;
    const Eigen::VectorXd a = llt.solve(r);
    const double nll = 0.5 * r.dot(a) + llt.matrixLLT().diagonal().array().log().sum() + 0.5 * n * std::log(2 * M_PI);
    if (!grad.empty()) {
      // d nll / d p = -1/2 tr((a a^T - K^-1) dK/dp); beta drops out (it minimises the quadratic form).
      const Eigen::MatrixXd W = a * a.transpose() - llt.solve(Eigen::MatrixXd::Identity(n, n));
      std::fill(grad.begin(), grad.end(), 0.0);
      for (int i = 0; i < n; ++i)
        for (int k = 0; k < n; ++k) {
          double rho, g;
          const double r2 = scaled_r2(h, &(*X)(i, 0), &(*X)(k, 0), d, int(X->outerStride()), int(X->outerStride()));
          correlation(kernel, r2, rho, g);
          const double w = -0.5 * W(i, k) * h.signal_var;
          for (int j = 0; j < d; ++j) {
            const double t = ((*X)(i, j) - (*X)(k, j)) / h.length[j];
            grad[j] += w * g * t * t;
          }
          grad[d] += w * rho;
        }
      if (!fixed_nugget) grad[d + 1] = -0.5 * h.nugget_var * W.trace();
    }
    if (nll < best) {
      best = nll;
      best_p = p;
    }
    return nll;
  }
};

double objective(const std::vector<double>& p, std::vector<double>& grad, void* data) {
  return static_cast<MlProblem*>(data)->eval(p, grad);
}

}  // namespace

Gp Gp::fit_ml(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const GpFitOptions& o) {
  check_data(X, y);
  const int d = int(X.cols());
  const double mean = y.mean();
  double var_y = (y.array() - mean).square().sum() / double(y.size());
  if (!(var_y > 0)) var_y = std::max(1e-12, 1e-6 * mean * mean);  // constant data: any small scale
  var_y = std::max(var_y, o.signal_var_min);
  MlProblem prob;
  prob.X = &X;
  prob.y = &y;
  prob.kernel = o.kernel;
  prob.H = basis_of(o.mean, X);
  if (prob.H.cols() >= X.rows()) throw InputError("", "GP: a linear mean needs more runs than inputs + 1");
  prob.fixed_nugget = o.nugget_var;
  prob.nugget_floor = o.nugget_floor_rel * var_y;
  const int np = d + 1 + (o.nugget_var ? 0 : 1);
  std::vector<double> lo(np), hi(np);
  for (int j = 0; j < d; ++j) {
    lo[j] = std::log(o.length_min);
    hi[j] = std::log(o.length_max);
  }
  lo[d] = std::log(std::max(1e-3 * var_y, o.signal_var_min));
  hi[d] = std::max(std::log(1e3 * var_y), lo[d] + std::log(10.0));
  if (!o.nugget_var) {
    lo[d + 1] = std::log(o.nugget_floor_rel * var_y);
    hi[d + 1] = std::log(var_y);
  }
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int s = 0; s < std::max(1, o.restarts); ++s) {
    std::vector<double> p(np);
    if (s == 0) {  // heuristic start: a third of the cube, the data's variance, a 1 % nugget
      for (int j = 0; j < d; ++j) p[j] = std::log(0.3);
      p[d] = std::clamp(std::log(var_y), lo[d], hi[d]);
      if (!o.nugget_var) p[d + 1] = std::log(std::max(1e-2 * var_y, std::exp(lo[d + 1])));
    } else {
      for (int k = 0; k < np; ++k) p[k] = lo[k] + u(rng) * (hi[k] - lo[k]);
    }
    nlopt::opt opt(nlopt::LD_LBFGS, unsigned(np));
    opt.set_lower_bounds(lo);
    opt.set_upper_bounds(hi);
    opt.set_min_objective(objective, &prob);
    opt.set_xtol_rel(1e-7);
    opt.set_ftol_rel(1e-10);
    opt.set_maxeval(o.max_evals);
    double f = 0;
    try {
      opt.optimize(p, f);
    } catch (const std::exception&) {
      // roundoff-limited or similar: the best point seen so far is kept by prob.best_p
    }
  }
  if (prob.best_p.empty()) throw RunError("GP: no usable hyperparameters (kernel matrix never positive definite)");
  return fit_fixed(X, y, o.kernel, prob.hyper(prob.best_p), o.mean);
}

GpPrediction Gp::predict(const Eigen::VectorXd& u) const {
  Eigen::VectorXd m, v;
  predict_many(u.transpose(), m, v);
  return {m[0], v[0]};
}

double Gp::predict_mean(const Eigen::VectorXd& u) const {
  const int n = int(X_.rows()), d = int(X_.cols());
  if (u.size() != d) throw InputError("", "GP: prediction point has the wrong dimension");
  double m = beta_[0];
  if (mean_ == GpMean::linear)
    for (int j = 0; j < d; ++j) m += beta_[j + 1] * u[j];
  for (int i = 0; i < n; ++i) {
    double rho, g;
    correlation(kernel_, scaled_r2(h_, &X_(i, 0), u.data(), d, int(X_.outerStride()), 1), rho, g);
    m += h_.signal_var * rho * alpha_[i];
  }
  return m;
}

void Gp::predict_many(const Eigen::MatrixXd& U, Eigen::VectorXd& mean, Eigen::VectorXd& var) const {
  const int m = int(U.rows()), n = int(X_.rows()), d = int(X_.cols());
  if (U.cols() != d) throw InputError("", "GP: prediction point has the wrong dimension");
  Eigen::MatrixXd Ks(n, m);  // k(x_i, u_q)
  for (int q = 0; q < m; ++q)
    for (int i = 0; i < n; ++i) {
      double rho, g;
      correlation(kernel_, scaled_r2(h_, &X_(i, 0), &U(q, 0), d, int(X_.outerStride()), int(U.outerStride())), rho, g);
      Ks(i, q) = h_.signal_var * rho;
    }
  const Eigen::MatrixXd Hs = basis(U);
  mean = Hs * beta_ + Ks.transpose() * alpha_;
  // var = s_f^2 - k^T K^-1 k + R^T (H^T K^-1 H)^-1 R, R = h - H^T K^-1 k: the last term is the GLS mean's uncertainty.
  const Eigen::MatrixXd V = llt_.matrixL().solve(Ks);
  const Eigen::MatrixXd R = Hs.transpose() - kinv_h_.transpose() * Ks;
  const Eigen::MatrixXd AR = hkh_.solve(R);
  var = (h_.signal_var - V.colwise().squaredNorm().transpose().array() +
         (R.array() * AR.array()).colwise().sum().transpose())
            .max(0.0);
}

GpLoo Gp::loo() const {
  const int n = int(y_.size());
  // Top-left block of the inverse of the bordered system [[K, H], [H^T, 0]]: LOO with the mean re-estimated.
  const Eigen::MatrixXd Kinv = llt_.solve(Eigen::MatrixXd::Identity(n, n));
  const Eigen::MatrixXd P = Kinv - kinv_h_ * hkh_.solve(kinv_h_.transpose());
  GpLoo r;
  for (int i = 0; i < n; ++i) {
    const double pii = P(i, i);
    r.mean.push_back(y_[i] - alpha_[i] / pii);
    r.var.push_back(1.0 / pii);
    r.z.push_back(alpha_[i] / std::sqrt(pii));
  }
  return r;
}

}  // namespace dd::calib
