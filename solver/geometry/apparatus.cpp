#include "solver/geometry/apparatus.hpp"

#include <algorithm>

namespace dd {

ApparatusWalls build_apparatus(const ApparatusGeometry& g, double wall_height_m, double margin_m) {
  const Vec3 ex = Vec3::UnitX(), ey = Vec3::UnitY(), ez = Vec3::UnitZ();
  const double wu = g.upper_width_m / 2, du = g.upper_depth_m / 2, hu = wall_height_m / 2;
  const double wl = g.lower_width_m / 2, dl = g.lower_depth_m / 2, zl = -g.lower_drop_m;
  const double s = g.slot_width_m / 2;
  ApparatusWalls a;
  auto& w = a.walls;
  w.push_back(make_rect_wall("upper_left", {-wu, 0, hu}, ey, du, ez, hu, kMaterialUpperBox));
  w.push_back(make_rect_wall("upper_right", {wu, 0, hu}, ey, du, ez, hu, kMaterialUpperBox));
  w.push_back(make_rect_wall("upper_front", {0, -du, hu}, ex, wu, ez, hu, kMaterialUpperBox));
  w.push_back(make_rect_wall("upper_back", {0, du, hu}, ex, wu, ez, hu, kMaterialUpperBox));
  const double floor_half = (wu - s) / 2;
  w.push_back(make_rect_wall("upper_floor_left", {-(wu + s) / 2, 0, 0}, ex, floor_half, ey, du, kMaterialUpperBox));
  w.push_back(make_rect_wall("upper_floor_right", {(wu + s) / 2, 0, 0}, ex, floor_half, ey, du, kMaterialUpperBox));
  w.push_back(make_rect_wall("flaps", {0, 0, 0}, ex, s, ey, du, kMaterialFlaps));
  for (auto& x : w) x.on_load_cell = true;
  // Floor plates and flaps are coplanar neighbours: a particle over a seam touches only the plate under its centre.
  for (std::size_t i = 4; i < 7; ++i) w[i].seam_group = 0;
  a.flap_index = 6;
  const double hl = g.lower_drop_m / 2;
  w.push_back(make_rect_wall("lower_left", {-wl, 0, zl + hl}, ey, dl, ez, hl, kMaterialLowerBox));
  w.push_back(make_rect_wall("lower_right", {wl, 0, zl + hl}, ey, dl, ez, hl, kMaterialLowerBox));
  w.push_back(make_rect_wall("lower_front", {0, -dl, zl + hl}, ex, wl, ez, hl, kMaterialLowerBox));
  w.push_back(make_rect_wall("lower_back", {0, dl, zl + hl}, ex, wl, ez, hl, kMaterialLowerBox));
  w.push_back(make_rect_wall("lower_floor", {0, 0, zl}, ex, wl, ey, dl, kMaterialLowerBox));

  const double xmax = std::max(wu, wl) + margin_m, ymax = std::max(du, dl) + margin_m;
  a.domain.lo = Vec3(-xmax, -ymax, zl - margin_m);
  a.domain.hi = Vec3(xmax, ymax, wall_height_m + margin_m);
  return a;
}

}  // namespace dd
