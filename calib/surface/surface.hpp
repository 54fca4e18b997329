#pragma once
/// Response surfaces over the (mu_pp, mu_r) field: bilinear on a full tensor grid, thin-plate-spline RBF on
/// scattered designs, with the leave-one-out (LOO) error of the RBF by Rippa's formula (Rippa 1999,
/// Adv. Comput. Math. 11: e_i = c_i / (A^-1)_ii).
#include <memory>
#include <string>
#include <vector>

namespace dd::calib {

struct Sample {
  double x = 0;  ///< mu_pp
  double y = 0;  ///< mu_r
  double v = 0;  ///< response, unit of the observable
};

/// Rectangle of the parameter field, mu_pp x mu_r (dimensionless).
struct Field {
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  double area() const { return (x1 - x0) * (y1 - y0); }
};

enum class SurfaceKind { automatic, bilinear, rbf };
SurfaceKind parse_surface_kind(const std::string& s);

class Surface {
 public:
  virtual ~Surface() = default;
  virtual double eval(double x, double y) const = 0;
  /// "bilinear" or "rbf-tps".
  virtual std::string name() const = 0;
};

/// Averages samples at (nearly) the same position; positions equal within 1e-9 of the field size.
std::vector<Sample> merge_duplicates(const std::vector<Sample>& s, const Field& f);

/// True when the samples occupy every node of a tensor grid of at least 2 x 2 distinct values.
bool is_full_grid(const std::vector<Sample>& merged, const Field& f);

/// Fits a surface. `automatic` picks bilinear on a full grid, else RBF. Throws InputError when bilinear is
/// requested on a non-grid or there are no samples. Coordinates are scaled to the unit square of `f` first.
std::unique_ptr<Surface> fit_surface(const std::vector<Sample>& samples, const Field& f, SurfaceKind kind,
                                     double smoothing = 0.0);

/// LOO residuals of the thin-plate RBF (with linear polynomial) through `merged`; empty for fewer than 4.
std::vector<double> rbf_loo_residuals(const std::vector<Sample>& merged, const Field& f, double smoothing = 0.0);

}  // namespace dd::calib
