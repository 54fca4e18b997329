#include "calib/calibrate/posterior.hpp"

#include <algorithm>
#include <cmath>
#include <nlopt.hpp>
#include <numeric>

namespace dd::calib {

namespace {

/// log of the standard normal CDF, without underflow in the far left tail.
double log_phi(double x) {
  if (x > -30) return std::log(0.5 * std::erfc(-x / std::sqrt(2.0)));
  return -0.5 * x * x - std::log(-x) - 0.5 * std::log(2 * M_PI);
}

double term(const Emulator& e, double mean, double var, const CalibrationConfig& c) {
  const EmTarget& t = e.target;
  if (t.arching) {
    const double sd = std::sqrt(var + e.var_seed + c.arching_sd * c.arching_sd);
    return log_phi((t.z > 0.5 ? mean - 0.5 : 0.5 - mean) / sd);
  }
  const double V = var + e.var_seed + t.var_meas + t.var_model;
  return -0.5 * ((t.z - mean) * (t.z - mean) / V + std::log(V));
}

std::vector<double> weighted_quantiles(const Eigen::VectorXd& x, const Eigen::VectorXd& w,
                                       const std::vector<double>& qs) {
  std::vector<int> idx(x.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::sort(idx.begin(), idx.end(), [&](int a, int b) { return x[a] < x[b]; });
  std::vector<double> out;
  for (double q : qs) {
    double cum = 0;
    double v = x[idx.back()];
    for (int i : idx) {
      cum += w[i];
      if (cum >= q) {
        v = x[i];
        break;
      }
    }
    out.push_back(v);
  }
  return out;
}

/// Maximises the log likelihood from `start` within the unit cube (BOBYQA: bounded, derivative-free).
std::vector<double> refine(const EmulatorSet& s, std::vector<double> start, const CalibrationConfig& c) {
  struct Data {
    const EmulatorSet* s;
    const CalibrationConfig* c;
  } data{&s, &c};
  nlopt::opt opt(nlopt::LN_BOBYQA, unsigned(start.size()));
  opt.set_lower_bounds(std::vector<double>(start.size(), 0.0));
  opt.set_upper_bounds(std::vector<double>(start.size(), 1.0));
  opt.set_max_objective(
      [](const std::vector<double>& x, std::vector<double>&, void* p) {
        const auto* d = static_cast<Data*>(p);
        return log_likelihood(*d->s, Eigen::Map<const Eigen::VectorXd>(x.data(), long(x.size())), *d->c);
      },
      &data);
  opt.set_xtol_abs(1e-6);
  opt.set_maxeval(300 * int(start.size()));
  double f = 0;
  std::vector<double> x = start;
  try {
    opt.optimize(x, f);
  } catch (const std::exception&) {
    return start;
  }
  return x;
}

}  // namespace

Eigen::VectorXd log_likelihood_many(const EmulatorSet& s, const Eigen::MatrixXd& U, const CalibrationConfig& c) {
  Eigen::VectorXd ll = Eigen::VectorXd::Zero(U.rows());
  for (const auto& e : s.ems) {
    Eigen::VectorXd mean, var;
    e.gp.predict_many(U, mean, var);
    for (int q = 0; q < int(U.rows()); ++q) ll[q] += term(e, mean[q], var[q], c);
  }
  return ll;
}

double log_likelihood(const EmulatorSet& s, const Eigen::VectorXd& u, const CalibrationConfig& c) {
  return log_likelihood_many(s, u.transpose(), c)[0];
}

std::vector<PrincipalAxis> principal_axes(const Eigen::MatrixXd& X, const Eigen::VectorXd& w) {
  std::vector<PrincipalAxis> out;
  if (X.rows() < 2) return out;
  const Eigen::RowVectorXd mu = w.transpose() * X;
  const Eigen::MatrixXd D = X.rowwise() - mu;
  const Eigen::MatrixXd C = D.transpose() * w.asDiagonal() * D;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(C);
  const double prior_sd = 1.0 / std::sqrt(12.0);  // uniform on [0, 1]
  for (int k = int(C.rows()) - 1; k >= 0; --k) {
    PrincipalAxis a;
    Eigen::VectorXd v = es.eigenvectors().col(k);
    int big = 0;
    v.cwiseAbs().maxCoeff(&big);
    if (v[big] < 0) v = -v;  // sign convention: the largest component positive
    a.direction.assign(v.data(), v.data() + v.size());
    a.sd = std::sqrt(std::max(0.0, es.eigenvalues()[k]));
    a.ratio = a.sd / prior_sd;
    out.push_back(a);
  }
  return out;
}

namespace {

/// The best point: the pool's point of largest likelihood, refined; the refined point only if it stays in NROY.
void best_point(const std::vector<EmulatorSet>& waves, const Eigen::MatrixXd& pool, const Eigen::VectorXd& ll,
                bool pool_is_nroy, const CalibrationConfig& c, Posterior& p) {
  int best = 0;
  ll.maxCoeff(&best);
  std::vector<double> start(pool.cols());
  for (int j = 0; j < int(pool.cols()); ++j) start[j] = pool(best, j);
  auto implausibility_of = [&](const std::vector<double>& u) {
    return nroy_implausibility(waves, Eigen::Map<const Eigen::VectorXd>(u.data(), long(u.size())).transpose(), c)[0];
  };
  p.best_u = refine(waves.back(), start, c);
  p.best_implausibility = implausibility_of(p.best_u);
  if (pool_is_nroy && p.best_implausibility > c.cutoff) {
    p.best_u = start;
    p.best_implausibility = implausibility_of(start);
  }
  p.best_loglik =
      log_likelihood(waves.back(), Eigen::Map<const Eigen::VectorXd>(p.best_u.data(), long(start.size())), c);
  p.best_in_nroy = p.best_implausibility <= c.cutoff;
}

/// Importance weights, the credible level, weighted quantiles and principal axes of the NROY sample.
void sample_statistics(const NroySample& nroy, const Eigen::VectorXd& ll, const CalibrationConfig& c, Posterior& p) {
  p.samples = nroy.points;
  p.loglik = ll;
  p.weight = (ll.array() - ll.maxCoeff()).exp();
  p.weight /= p.weight.sum();
  p.ess = 1.0 / p.weight.squaredNorm();
  std::vector<int> idx(ll.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::sort(idx.begin(), idx.end(), [&](int a, int b) { return ll[a] > ll[b]; });
  double cum = 0;
  p.credible_loglik = ll[idx.back()];
  for (int i : idx) {
    cum += p.weight[i];
    if (cum >= c.credible) {
      p.credible_loglik = ll[i];
      break;
    }
  }
  const double a = 0.5 * (1 - c.credible);
  for (int j = 0; j < c.dim(); ++j) {
    const Eigen::VectorXd col = p.samples.col(j);
    p.mean_u.push_back(p.weight.dot(col));
    const auto q = weighted_quantiles(col, p.weight, {a, 0.5, 1 - a});
    p.q_lo_u.push_back(q[0]);
    p.q_mid_u.push_back(q[1]);
    p.q_hi_u.push_back(q[2]);
  }
  p.axes = principal_axes(p.samples, p.weight);
  p.nroy_axes = principal_axes(p.samples, Eigen::VectorXd::Constant(p.samples.rows(), 1.0 / double(p.samples.rows())));
}

}  // namespace

Posterior posterior(const std::vector<EmulatorSet>& waves, const NroySample& nroy, const Eigen::MatrixXd& fallback,
                    const CalibrationConfig& c) {
  Posterior p;
  const bool have = nroy.points.rows() > 0;
  const Eigen::MatrixXd& pool = have ? nroy.points : fallback;
  const Eigen::VectorXd ll = log_likelihood_many(waves.back(), pool, c);
  best_point(waves, pool, ll, have, c, p);
  if (have) sample_statistics(nroy, ll, c, p);
  return p;
}

bool in_credible_region(const Posterior& p, const std::vector<EmulatorSet>& waves, const Eigen::VectorXd& u,
                        const CalibrationConfig& c) {
  if (p.samples.rows() == 0) return false;
  if (nroy_implausibility(waves, u.transpose(), c)[0] > c.cutoff) return false;
  return log_likelihood(waves.back(), u, c) >= p.credible_loglik;
}

}  // namespace dd::calib
