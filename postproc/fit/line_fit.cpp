#include "postproc/fit/line_fit.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace dd::postproc {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kMadToSigma = 1.4826;  ///< MAD of a normal distribution times this = sigma
constexpr std::size_t kMaxPairsPoints = 800;

double median(std::vector<double> x) {
  if (x.empty()) return 0.0;
  const std::size_t mid = x.size() / 2;
  std::nth_element(x.begin(), x.begin() + static_cast<long>(mid), x.end());
  double m = x[mid];
  if (x.size() % 2 == 0) {
    m = 0.5 * (m + *std::max_element(x.begin(), x.begin() + static_cast<long>(mid)));
  }
  return m;
}

LineFit least_squares_subset(const std::vector<double>& u, const std::vector<double>& v,
                             const std::vector<char>& use) {
  LineFit f;
  f.n_points = u.size();
  double su = 0, sv = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < u.size(); ++i) {
    if (!use[i]) continue;
    su += u[i];
    sv += v[i];
    ++n;
  }
  f.n_inliers = n;
  if (n < 3) return f;
  const double mu = su / static_cast<double>(n), mv = sv / static_cast<double>(n);
  double suu = 0, suv = 0, svv = 0;
  f.u_min = 1e300;
  f.u_max = -1e300;
  for (std::size_t i = 0; i < u.size(); ++i) {
    if (!use[i]) continue;
    const double du = u[i] - mu, dv = v[i] - mv;
    suu += du * du;
    suv += du * dv;
    svv += dv * dv;
    f.u_min = std::min(f.u_min, u[i]);
    f.u_max = std::max(f.u_max, u[i]);
  }
  if (suu <= 0.0) return f;
  f.slope = suv / suu;
  f.intercept = mv - f.slope * mu;
  double sse = 0;
  for (std::size_t i = 0; i < u.size(); ++i) {
    if (!use[i]) continue;
    const double r = v[i] - (f.slope * u[i] + f.intercept);
    sse += r * r;
  }
  f.r2 = svv > 0.0 ? 1.0 - sse / svv : 1.0;
  f.rms_residual = std::sqrt(sse / static_cast<double>(n));
  f.slope_stderr = std::sqrt(sse / static_cast<double>(n - 2) / suu);
  f.ok = true;
  return f;
}

double theil_sen_slope(const std::vector<double>& u, const std::vector<double>& v) {
  const std::size_t n = u.size();
  std::vector<double> slopes;
  const std::size_t step = n > kMaxPairsPoints ? (n + kMaxPairsPoints - 1) / kMaxPairsPoints : 1;
  slopes.reserve((n / step) * (n / step) / 2 + 1);
  for (std::size_t i = 0; i < n; i += step) {
    for (std::size_t j = i + 1; j < n; j += step) {
      const double du = u[j] - u[i];
      if (std::abs(du) > 0.0) slopes.push_back((v[j] - v[i]) / du);
    }
  }
  return median(slopes);
}

}  // namespace

LineFit fit_least_squares(const std::vector<double>& u, const std::vector<double>& v) {
  return least_squares_subset(u, v, std::vector<char>(u.size(), 1));
}

LineFit fit_robust(const std::vector<double>& u, const std::vector<double>& v, double min_tolerance, double k) {
  LineFit none;
  none.n_points = u.size();
  if (u.size() < 3 || u.size() != v.size()) return none;
  double slope = theil_sen_slope(u, v);
  std::vector<double> offs(u.size());
  for (std::size_t i = 0; i < u.size(); ++i) offs[i] = v[i] - slope * u[i];
  double intercept = median(offs);
  LineFit fit = none;
  for (int round = 0; round < 3; ++round) {
    std::vector<double> res(u.size());
    for (std::size_t i = 0; i < u.size(); ++i) res[i] = std::abs(v[i] - (slope * u[i] + intercept));
    const double tol = std::max(min_tolerance, k * kMadToSigma * median(res));
    std::vector<char> use(u.size());
    for (std::size_t i = 0; i < u.size(); ++i) use[i] = res[i] <= tol ? 1 : 0;
    LineFit next = least_squares_subset(u, v, use);
    if (!next.ok) break;
    fit = next;
    slope = fit.slope;
    intercept = fit.intercept;
  }
  return fit;
}

double slope_angle_deg(double slope) { return std::atan(std::abs(slope)) * 180.0 / kPi; }

double slope_angle_uncertainty_deg(double slope, double slope_stderr) {
  return slope_stderr / (1.0 + slope * slope) * 180.0 / kPi;
}

}  // namespace dd::postproc
