#pragma once
/// Bridge to the post-processing library (dd_postproc): shear and repose angles of a run file's final snapshot.
/// Data flow: solver (run file) -> postproc (profiles, slope fits) -> calib (results table).
#include <limits>
#include <string>

namespace dd::calib {

struct AngleResult {
  double shear_angle_left_deg, shear_angle_right_deg;  ///< shear zone angles in the upper box, deg; NaN = n/a
  double aor_left_deg, aor_right_deg;                  ///< angles of repose in the lower box, deg; NaN = n/a
  /// postproc's fit flags, "quantity_side:flag" joined by ';' (e.g. "aor_left:heap_too_small;shear_left:no_crater"),
  /// empty when every side fitted normally. An arching run gives small AORs flagged heap_too_small (not an error).
  std::string flags;
};

/// Profile resolution of the measurement (postproc BandOptions), in particle diameters.
struct AngleOptions {
  double band_width_diameters = 1.0;       ///< postproc default; 0.5 for small rigs (few particles per slope)
  double slice_thickness_diameters = 4.0;  ///< depth slices averaged per band
  /// Particles faster than this (m/s, from the snapshot's velocity_m_s) are left out of the profiles: a run still
  /// discharging at its last snapshot would otherwise measure the falling stream as the heap crest. Infinity = off.
  double max_speed_m_s = 0.2;
};

/// Measures the angles of the final snapshot (/snapshots@final) of `run_h5` with postproc's fit defaults
/// (docs/angles.md). Throws RunError naming the file when the snapshot cannot be read or measured.
AngleResult measure_angles(const std::string& run_h5, const AngleOptions& options = {});

}  // namespace dd::calib
