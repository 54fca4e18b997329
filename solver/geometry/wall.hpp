#pragma once
/// Static walls: finite rectangles (an infinite plane is a rectangle with infinite half-extents).
#include <limits>
#include <string>
#include <vector>

#include "solver/core/vec.hpp"

namespace dd {

struct RectWall {
  std::string name;
  Vec3 centre = Vec3::Zero();
  Vec3 u = Vec3::UnitX();  ///< in-plane unit axis
  Vec3 v = Vec3::UnitY();  ///< in-plane unit axis, orthogonal to u
  double half_u = std::numeric_limits<double>::infinity();  ///< m
  double half_v = std::numeric_limits<double>::infinity();  ///< m
  int material = 0;        ///< index into the wall material table
  int seam_group = -1;     ///< coplanar neighbours: a contact past this wall's edge is left to the neighbour
  bool on_load_cell = false;  ///< part of the upper box (its force is what the load cells feel)
  bool active = true;

  /// Closest point of the rectangle to p, and whether p projects inside the rectangle.
  Vec3 closest_point(const Vec3& p, bool* inside = nullptr) const {
    const Vec3 d = p - centre;
    const double a = d.dot(u), b = d.dot(v);
    const double ca = a < -half_u ? -half_u : (a > half_u ? half_u : a);
    const double cb = b < -half_v ? -half_v : (b > half_v ? half_v : b);
    if (inside) *inside = (ca == a && cb == b);
    return centre + ca * u + cb * v;
  }
  bool projects_inside(const Vec3& p) const {
    const Vec3 d = p - centre;
    return std::abs(d.dot(u)) <= half_u && std::abs(d.dot(v)) <= half_v;
  }
};

/// A rectangle of half-extents half_u along u and half_v along v around `centre`, with a wall material index.
inline RectWall make_rect_wall(std::string name, const Vec3& centre, const Vec3& u, double half_u, const Vec3& v,
                               double half_v, int material = 0) {
  RectWall w;
  w.name = std::move(name);
  w.centre = centre;
  w.u = u;
  w.v = v;
  w.half_u = half_u;
  w.half_v = half_v;
  w.material = material;
  return w;
}

/// An axis-aligned box in which every particle must stay (the guard for lost particles).
struct DomainBox {
  Vec3 lo = Vec3::Zero();
  Vec3 hi = Vec3::Zero();
  bool contains(const Vec3& p) const {
    return p.x() >= lo.x() && p.y() >= lo.y() && p.z() >= lo.z() && p.x() <= hi.x() && p.y() <= hi.y() &&
           p.z() <= hi.z();
  }
};

}  // namespace dd
