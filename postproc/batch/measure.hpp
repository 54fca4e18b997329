#pragma once
/// One entry point per input file for the CLI and batch runs: detects the kind of input (HDF5 run file,
/// LIGGGHTS dump, photo), measures it and returns table rows (one per quantity and side).
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "postproc/drawdown/drawdown_fit.hpp"
#include "postproc/image/photo_profiles.hpp"
#include "postproc/particles/particle_profiles.hpp"
#include "postproc/roi/surface_roi.hpp"

namespace dd::postproc {

enum class Mode { drawdown, drum, roi };

struct MeasureOptions {
  Mode mode = Mode::drawdown;
  std::string case_path;         ///< geometry from a case file (else /geometry, the calibration, or defaults)
  std::string calib_path;        ///< photo calibration (drawdown photos)
  std::string snapshot;          ///< run file: snapshot name or label; dump: timestep ("" = final / last)
  std::optional<double> opening_mm;  ///< overrides the slot width (photos; also labels the aggregate)
  std::string roi;               ///< roi mode: "circle:CX,CY,R" or "poly:..."
  BandOptions bands;
  PhotoOptions photo;
  SurfaceOptions surface;
  std::string annotate_path;     ///< write the annotated PNG here ("" = none)
  /// LIGGGHTS dumps only: the position of our origin in the dump's frame, m (ours = dump - offset; --frame-offset).
  Eigen::Vector3d frame_offset_m = Eigen::Vector3d::Zero();
};

/// One table row: a file and side.
struct ResultRow {
  std::string file;
  std::string kind;      ///< run, dump, photo, drum, roi
  std::string quantity;  ///< shear, aor, surface
  std::string side;      ///< left, right, or - (surface)
  double opening_mm = std::numeric_limits<double>::quiet_NaN();
  double angle_deg = std::numeric_limits<double>::quiet_NaN();
  double uncertainty_deg = std::numeric_limits<double>::quiet_NaN();
  double r2 = std::numeric_limits<double>::quiet_NaN();
  std::size_t n_points = 0;
  std::string flag;
  std::optional<double> mass_loss_kg;
  std::optional<std::size_t> particles;          ///< particles in the snapshot (run files, dumps)
  std::optional<std::size_t> particles_outside;  ///< of those, centres in neither box (not measured)
};

/// A crater wall or heap flank fitted on fewer points than this (inliers of the final fit) is reported, but
/// dem-angles warns that its angle is not stable (docs/angles.md).
constexpr std::size_t kMinStableFitPoints = 6;

/// True for a shear or AOR row whose fit had too few points for a stable angle: flag too_few_points, or a valid
/// angle on fewer than kMinStableFitPoints points. Rows flagged no_crater or heap_too_small are not sparse fits.
bool sparse_fit(const ResultRow& row);

/// The one-line stderr notes for the rows of one file: particles outside the apparatus (if any) and each sparse
/// fit. Each string is one line without the trailing newline.
std::vector<std::string> measurement_notes(const std::vector<ResultRow>& rows_of_one_file);

/// Opening from a file name: the first "<number>mm" (e.g. wetsand_120mm_run2.jpg -> 120); nullopt if none.
std::optional<double> opening_from_name(const std::string& path);

/// Measures one input. Throws the postproc error types (InputError, NoMaterialError, IoError).
std::vector<ResultRow> measure_file(const std::string& path, const MeasureOptions& options);

/// Expands folders into their inputs (run files, dumps, images; sorted; hidden and .part files skipped).
/// IoError if a path does not exist.
std::vector<std::string> expand_inputs(const std::vector<std::string>& paths);

}  // namespace dd::postproc

namespace dd::postproc {

/// Angles of one snapshot of a run file (default: /snapshots@final) with the default options; the entry point for
/// other tools (e.g. calib's angles bridge).
DrawdownAngles measure_run_angles(const std::string& run_h5, const std::string& snapshot = "",
                                  const FitOptions& fit = {}, const BandOptions& bands = {});

}  // namespace dd::postproc
