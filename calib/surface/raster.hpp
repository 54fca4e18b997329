#pragma once
/// A fine raster over the parameter field (cell centres), masks on it, their areas and connected parts.
#include <cstdint>
#include <functional>
#include <vector>

#include "calib/surface/surface.hpp"

namespace dd::calib {

struct Raster {
  Field field;
  int nx = 200, ny = 200;
  std::vector<double> v;  ///< row-major, index j * nx + i; j along mu_r, i along mu_pp

  double x(int i) const { return field.x0 + (i + 0.5) * (field.x1 - field.x0) / nx; }
  double y(int j) const { return field.y0 + (j + 0.5) * (field.y1 - field.y0) / ny; }
  double cell_area() const { return field.area() / (double(nx) * ny); }
  double at(int i, int j) const { return v[size_t(j) * nx + i]; }
};

using Mask = std::vector<std::uint8_t>;

/// Samples `f` at every cell centre.
Raster rasterize(const Field& field, int nx, int ny, const std::function<double(double, double)>& f);
Raster rasterize(const Field& field, int nx, int ny, const Surface& s);

/// Cells with |v - centre| <= half_width.
Mask band_mask(const Raster& r, double centre, double half_width);
/// Cells with v >= threshold (above = true) or v < threshold (above = false).
Mask threshold_mask(const Raster& r, double threshold, bool above);
Mask all_mask(const Raster& r);
Mask mask_and(const Mask& a, const Mask& b);
size_t count(const Mask& m);

enum class Connectivity { four, eight };

/// Labels the connected parts of a mask; label 0 = outside, 1..n = parts. Returns n.
int label_components(const Mask& m, int nx, int ny, Connectivity c, std::vector<int>* labels = nullptr);

}  // namespace dd::calib
