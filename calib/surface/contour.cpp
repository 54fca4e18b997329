#include "calib/surface/contour.hpp"

namespace dd::calib {

std::vector<Segment> iso_segments(const Raster& r, double level) {
  std::vector<Segment> out;
  for (int j = 0; j + 1 < r.ny; ++j) {
    for (int i = 0; i + 1 < r.nx; ++i) {
      // Corners counter-clockwise from bottom-left: a(i,j) b(i+1,j) c(i+1,j+1) d(i,j+1).
      const double va = r.at(i, j), vb = r.at(i + 1, j), vc = r.at(i + 1, j + 1), vd = r.at(i, j + 1);
      const int code = (va >= level) | (vb >= level) << 1 | (vc >= level) << 2 | (vd >= level) << 3;
      if (code == 0 || code == 15) continue;
      const double xa = r.x(i), xb = r.x(i + 1), ya = r.y(j), yd = r.y(j + 1);
      auto lerp = [&](double v0, double v1) { return (level - v0) / (v1 - v0); };
      // Edge crossing points: 0 bottom (a-b), 1 right (b-c), 2 top (d-c), 3 left (a-d).
      auto edge = [&](int e, double& x, double& y) {
        switch (e) {
          case 0: x = xa + lerp(va, vb) * (xb - xa); y = ya; break;
          case 1: x = xb; y = ya + lerp(vb, vc) * (yd - ya); break;
          case 2: x = xa + lerp(vd, vc) * (xb - xa); y = yd; break;
          default: x = xa; y = ya + lerp(va, vd) * (yd - ya); break;
        }
      };
      auto add = [&](int e0, int e1) {
        Segment s{};
        edge(e0, s.x0, s.y0);
        edge(e1, s.x1, s.y1);
        out.push_back(s);
      };
      const bool centre_high = 0.25 * (va + vb + vc + vd) >= level;
      switch (code) {
        case 1: case 14: add(3, 0); break;
        case 2: case 13: add(0, 1); break;
        case 3: case 12: add(3, 1); break;
        case 4: case 11: add(1, 2); break;
        case 6: case 9: add(0, 2); break;
        case 7: case 8: add(3, 2); break;
        case 5:
          if (centre_high) { add(3, 2); add(0, 1); } else { add(3, 0); add(1, 2); }
          break;
        case 10:
          if (centre_high) { add(3, 0); add(1, 2); } else { add(0, 1); add(3, 2); }
          break;
        default: break;
      }
    }
  }
  return out;
}

std::vector<Segment> mask_outline(const Mask& m, const Raster& like) {
  Raster r = like;
  for (size_t k = 0; k < m.size(); ++k) r.v[k] = m[k] ? 1.0 : 0.0;
  return iso_segments(r, 0.5);
}

}  // namespace dd::calib
