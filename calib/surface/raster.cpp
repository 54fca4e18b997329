#include "calib/surface/raster.hpp"

#include <cmath>

namespace dd::calib {

Raster rasterize(const Field& field, int nx, int ny, const std::function<double(double, double)>& f) {
  Raster r;
  r.field = field;
  r.nx = nx;
  r.ny = ny;
  r.v.resize(size_t(nx) * ny);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) r.v[size_t(j) * nx + i] = f(r.x(i), r.y(j));
  return r;
}

Raster rasterize(const Field& field, int nx, int ny, const Surface& s) {
  return rasterize(field, nx, ny, [&](double x, double y) { return s.eval(x, y); });
}

Mask band_mask(const Raster& r, double centre, double half_width) {
  Mask m(r.v.size());
  for (size_t k = 0; k < m.size(); ++k) m[k] = std::abs(r.v[k] - centre) <= half_width;
  return m;
}

Mask threshold_mask(const Raster& r, double threshold, bool above) {
  Mask m(r.v.size());
  for (size_t k = 0; k < m.size(); ++k) m[k] = above ? r.v[k] >= threshold : r.v[k] < threshold;
  return m;
}

Mask all_mask(const Raster& r) { return Mask(r.v.size(), 1); }

Mask mask_and(const Mask& a, const Mask& b) {
  Mask m(a.size());
  for (size_t k = 0; k < m.size(); ++k) m[k] = a[k] && b[k];
  return m;
}

size_t count(const Mask& m) {
  size_t n = 0;
  for (auto b : m) n += b ? 1 : 0;
  return n;
}

int label_components(const Mask& m, int nx, int ny, Connectivity c, std::vector<int>* labels_out) {
  std::vector<int> labels(m.size(), 0);
  std::vector<int> stack;
  int n = 0;
  const int reach = (c == Connectivity::eight) ? 1 : 0;
  for (int start = 0; start < nx * ny; ++start) {
    if (!m[start] || labels[start]) continue;
    labels[start] = ++n;
    stack.push_back(start);
    while (!stack.empty()) {
      const int k = stack.back();
      stack.pop_back();
      const int i = k % nx, j = k / nx;
      for (int dj = -1; dj <= 1; ++dj) {
        for (int di = -1; di <= 1; ++di) {
          if ((di == 0 && dj == 0) || (reach == 0 && di != 0 && dj != 0)) continue;
          const int a = i + di, b = j + dj;
          if (a < 0 || b < 0 || a >= nx || b >= ny) continue;
          const int q = b * nx + a;
          if (m[q] && !labels[q]) {
            labels[q] = n;
            stack.push_back(q);
          }
        }
      }
    }
  }
  if (labels_out) *labels_out = std::move(labels);
  return n;
}

}  // namespace dd::calib
