#pragma once
/// A 3-vector of plain doubles for the contact formulas that the scalar law and the batch kernel share
/// (contact_law.hpp contact_kernel): inside the batch kernel's `omp simd` loop each double is one lane. Every
/// operation is written out in the order Eigen forms it for a Vector3d (dot products (x x' + y y') + z z', the
/// textbook cross product, component-wise sums and scalings), so Vec3 code and L3 code round alike.
#include <cmath>

#include "solver/core/vec.hpp"

namespace dd::contact {

struct L3 {
  double x, y, z;
};

DD_INLINE L3 lane(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
DD_INLINE Vec3 vec(const L3& v) { return Vec3(v.x, v.y, v.z); }
DD_INLINE L3 operator+(const L3& a, const L3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
DD_INLINE L3 operator-(const L3& a, const L3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
DD_INLINE L3 operator*(double s, const L3& a) { return {s * a.x, s * a.y, s * a.z}; }
DD_INLINE L3 operator*(const L3& a, double s) { return {a.x * s, a.y * s, a.z * s}; }
DD_INLINE double dot(const L3& a, const L3& b) { return (a.x * b.x + a.y * b.y) + a.z * b.z; }
DD_INLINE double norm(const L3& a) { return std::sqrt(dot(a, a)); }
DD_INLINE L3 cross(const L3& a, const L3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
/// The part of a normal to the unit vector n: a - (a.n) n.
DD_INLINE L3 tangential_part(const L3& a, const L3& n) { return a - dot(a, n) * n; }
/// Branch-free choice (both sides are computed; the batch kernel's lanes cannot branch).
DD_INLINE L3 select(bool c, const L3& a, const L3& b) {
  return {c ? a.x : b.x, c ? a.y : b.y, c ? a.z : b.z};
}

}  // namespace dd::contact
