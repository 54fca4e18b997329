#pragma once
/// Where a particle centre lies in the apparatus, and the frame offset of a foreign dump (a LIGGGHTS deck written
/// in its own coordinates), shared by dem-angles and dem-import-liggghts (docs/angles.md, docs/liggghts.md).
#include <cmath>
#include <cstdlib>
#include <optional>
#include <string>

#include "solver/core/vec.hpp"
#include "solver/geometry/apparatus_geometry.hpp"

namespace dd {

enum class ApparatusRegion { upper_box, lower_box, outside };

/// Upper box: z > 0 over the upper box's footprint (|x| < w/2, |y| < d/2; no upper limit). Lower box: between its
/// floor and z = 0 over its footprint. Anything else (beside the boxes, below the lower floor, on a boundary)
/// is outside. These are the regions the angle profiles read (postproc/particles/particle_profiles.cpp).
inline ApparatusRegion apparatus_region(const ApparatusGeometry& g, const Vec3& x) {
  if (x.z() > 0.0 && std::abs(x.x()) < 0.5 * g.upper_width_m && std::abs(x.y()) < 0.5 * g.upper_depth_m)
    return ApparatusRegion::upper_box;
  if (x.z() < 0.0 && x.z() > g.lower_floor_z_m() && std::abs(x.x()) < 0.5 * g.lower_width_m &&
      std::abs(x.y()) < 0.5 * g.lower_depth_m)
    return ApparatusRegion::lower_box;
  return ApparatusRegion::outside;
}

/// Parses a frame offset "DX,DY,DZ" (metres): the position of our origin in the dump's frame, so that
/// ours = dump - offset. Exactly three finite numbers; on failure returns nullopt and says why in `problem`.
inline std::optional<Vec3> parse_frame_offset(const std::string& text, std::string* problem) {
  Vec3 v;
  std::size_t start = 0;
  int k = 0;
  for (;; ++k) {
    const std::size_t comma = text.find(',', start);
    const std::string tok = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (k >= 3) {
      if (problem) *problem = "expected 3 components DX,DY,DZ (metres), got more in '" + text + "'";
      return std::nullopt;
    }
    char* end = nullptr;
    const double d = std::strtod(tok.c_str(), &end);
    const bool blank = tok.find_first_not_of(" \t") == std::string::npos;
    while (end && (*end == ' ' || *end == '\t')) ++end;
    if (blank || end == tok.c_str() || *end != '\0') {
      if (problem) *problem = "component " + std::to_string(k + 1) + " '" + tok + "' of '" + text +
                              "' is not a number (expected DX,DY,DZ in metres)";
      return std::nullopt;
    }
    if (!std::isfinite(d)) {
      if (problem) *problem = "component " + std::to_string(k + 1) + " of '" + text + "' is not finite";
      return std::nullopt;
    }
    v[k] = d;
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (k != 2) {
    if (problem)
      *problem = "expected 3 components DX,DY,DZ (metres), got " + std::to_string(k + 1) + " in '" + text + "'";
    return std::nullopt;
  }
  return v;
}

}  // namespace dd
