#include "calib/surface/surface.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "calib/errors.hpp"

namespace dd::calib {

SurfaceKind parse_surface_kind(const std::string& s) {
  if (s == "auto") return SurfaceKind::automatic;
  if (s == "bilinear") return SurfaceKind::bilinear;
  if (s == "rbf") return SurfaceKind::rbf;
  throw InputError("", "surface kind '" + s + "' is not auto|bilinear|rbf");
}

namespace {

double tol_of(const Field& f) { return 1e-9 * std::max(f.x1 - f.x0, f.y1 - f.y0); }

std::vector<double> unique_sorted(std::vector<double> v, double tol) {
  std::sort(v.begin(), v.end());
  std::vector<double> out;
  for (double a : v)
    if (out.empty() || a - out.back() > tol) out.push_back(a);
  return out;
}

int find(const std::vector<double>& axis, double a, double tol) {
  for (size_t i = 0; i < axis.size(); ++i)
    if (std::abs(axis[i] - a) <= tol) return static_cast<int>(i);
  return -1;
}

class BilinearSurface : public Surface {
 public:
  BilinearSurface(std::vector<double> xs, std::vector<double> ys, std::vector<double> v)
      : xs_(std::move(xs)), ys_(std::move(ys)), v_(std::move(v)) {}
  double eval(double x, double y) const override {
    const auto [i, tx] = locate(xs_, x);
    const auto [j, ty] = locate(ys_, y);
    const size_t nx = xs_.size();
    auto at = [&](size_t a, size_t b) { return v_[b * nx + a]; };
    return (1 - tx) * (1 - ty) * at(i, j) + tx * (1 - ty) * at(i + 1, j) + (1 - tx) * ty * at(i, j + 1) +
           tx * ty * at(i + 1, j + 1);
  }
  std::string name() const override { return "bilinear"; }

 private:
  /// Interval index and local coordinate; clamped (constant extrapolation) outside the grid.
  static std::pair<size_t, double> locate(const std::vector<double>& a, double x) {
    if (x <= a.front()) return {0, 0.0};
    if (x >= a.back()) return {a.size() - 2, 1.0};
    const size_t i = std::upper_bound(a.begin(), a.end(), x) - a.begin() - 1;
    return {i, (x - a[i]) / (a[i + 1] - a[i])};
  }
  std::vector<double> xs_, ys_, v_;
};

/// Thin-plate spline phi(r) = r^2 log r.
double tps(double r2) { return r2 > 0 ? 0.5 * r2 * std::log(r2) : 0.0; }

Eigen::MatrixXd scale(const std::vector<Sample>& s, const Field& f) {
  Eigen::MatrixXd p(s.size(), 2);
  for (size_t i = 0; i < s.size(); ++i) {
    p(i, 0) = (s[i].x - f.x0) / (f.x1 - f.x0);
    p(i, 1) = (s[i].y - f.y0) / (f.y1 - f.y0);
  }
  return p;
}

/// Augmented system [A + lambda I, P; P^T, 0] of the TPS with linear polynomial.
Eigen::MatrixXd system_matrix(const Eigen::MatrixXd& p, double smoothing) {
  const Eigen::Index n = p.rows();
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n + 3, n + 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) m(i, j) = tps((p.row(i) - p.row(j)).squaredNorm());
    m(i, i) += smoothing;
    m(i, n) = m(n, i) = 1.0;
    m(i, n + 1) = m(n + 1, i) = p(i, 0);
    m(i, n + 2) = m(n + 2, i) = p(i, 1);
  }
  return m;
}

class RbfSurface : public Surface {
 public:
  RbfSurface(const std::vector<Sample>& s, const Field& f, double smoothing) : f_(f), p_(scale(s, f)) {
    const Eigen::Index n = p_.rows();
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n + 3);
    for (Eigen::Index i = 0; i < n; ++i) rhs(i) = s[i].v;
    coef_ = system_matrix(p_, smoothing).fullPivLu().solve(rhs);
  }
  double eval(double x, double y) const override {
    const double u = (x - f_.x0) / (f_.x1 - f_.x0), w = (y - f_.y0) / (f_.y1 - f_.y0);
    const Eigen::Index n = p_.rows();
    double s = coef_(n) + coef_(n + 1) * u + coef_(n + 2) * w;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double dx = u - p_(i, 0), dy = w - p_(i, 1);
      s += coef_(i) * tps(dx * dx + dy * dy);
    }
    return s;
  }
  std::string name() const override { return "rbf-tps"; }

 private:
  Field f_;
  Eigen::MatrixXd p_;
  Eigen::VectorXd coef_;
};

/// Fewer than 3 points (or collinear ones) cannot carry the linear part: use their mean.
class ConstantSurface : public Surface {
 public:
  explicit ConstantSurface(double v) : v_(v) {}
  double eval(double, double) const override { return v_; }
  std::string name() const override { return "constant"; }

 private:
  double v_;
};

}  // namespace

std::vector<Sample> merge_duplicates(const std::vector<Sample>& s, const Field& f) {
  const double tol = tol_of(f);
  std::vector<Sample> out;
  std::vector<int> count;
  for (const auto& a : s) {
    bool merged = false;
    for (size_t i = 0; i < out.size() && !merged; ++i) {
      if (std::abs(out[i].x - a.x) <= tol && std::abs(out[i].y - a.y) <= tol) {
        out[i].v = (out[i].v * count[i] + a.v) / (count[i] + 1);
        ++count[i];
        merged = true;
      }
    }
    if (!merged) {
      out.push_back(a);
      count.push_back(1);
    }
  }
  return out;
}

/// Distinct mu_pp and mu_r values of the samples (within the field's tolerance), sorted.
std::pair<std::vector<double>, std::vector<double>> grid_axes(const std::vector<Sample>& m, const Field& f) {
  const double tol = tol_of(f);
  std::vector<double> xs, ys;
  for (const auto& s : m) {
    xs.push_back(s.x);
    ys.push_back(s.y);
  }
  return {unique_sorted(xs, tol), unique_sorted(ys, tol)};
}

bool is_full_grid(const std::vector<Sample>& m, const Field& f) {
  const auto [ux, uy] = grid_axes(m, f);
  return ux.size() >= 2 && uy.size() >= 2 && ux.size() * uy.size() == m.size();
}

std::unique_ptr<Surface> fit_surface(const std::vector<Sample>& samples, const Field& f, SurfaceKind kind,
                                     double smoothing) {
  if (samples.empty()) throw InputError("", "no samples to fit a surface to");
  const auto m = merge_duplicates(samples, f);
  const bool grid = is_full_grid(m, f);
  if (kind == SurfaceKind::bilinear && !grid)
    throw InputError("", "bilinear surface needs a full grid of ok runs (" + std::to_string(m.size()) +
                             " points do not form one); use --surface rbf");
  if (grid && kind != SurfaceKind::rbf) {
    const double tol = tol_of(f);
    const auto [ux, uy] = grid_axes(m, f);
    std::vector<double> v(ux.size() * uy.size());
    for (const auto& s : m) v[find(uy, s.y, tol) * ux.size() + find(ux, s.x, tol)] = s.v;
    return std::make_unique<BilinearSurface>(ux, uy, v);
  }
  if (m.size() < 3) {
    double mean = 0;
    for (const auto& s : m) mean += s.v / m.size();
    return std::make_unique<ConstantSurface>(mean);
  }
  return std::make_unique<RbfSurface>(m, f, smoothing);
}

std::vector<double> rbf_loo_residuals(const std::vector<Sample>& m, const Field& f, double smoothing) {
  if (m.size() < 4) return {};
  const Eigen::MatrixXd p = scale(m, f);
  const Eigen::Index n = p.rows();
  const Eigen::MatrixXd inv = system_matrix(p, smoothing).fullPivLu().inverse();
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n + 3);
  for (Eigen::Index i = 0; i < n; ++i) rhs(i) = m[i].v;
  const Eigen::VectorXd c = inv * rhs;
  std::vector<double> e(n);
  for (Eigen::Index i = 0; i < n; ++i) e[i] = c(i) / inv(i, i);  // Rippa's formula
  return e;
}

}  // namespace dd::calib
