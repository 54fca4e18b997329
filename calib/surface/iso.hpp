#pragma once
/// Iso-band analysis of a sweep (the paper's contour overlap method, sections 4.1-4.2): for each CED (and AED),
/// a response surface per observable and opening, the band where it lies within the measurement's tolerance,
/// the arching region, the overlap of all of them, its connected parts and the best point.
#include <optional>
#include <string>
#include <vector>

#include "calib/surface/raster.hpp"
#include "calib/surface/surface.hpp"
#include "calib/table/measurements.hpp"
#include "calib/table/results_table.hpp"

namespace dd::calib {

struct IsoOptions {
  int nx = 200, ny = 200;  ///< raster cells along mu_pp and mu_r
  SurfaceKind kind = SurfaceKind::automatic;
  double smoothing = 0.0;  ///< RBF ridge term added to the diagonal (0 = interpolate)
  Connectivity connectivity = Connectivity::four;
  /// Openings that flowed in the experiment must flow in the simulation (P(arching) < 0.5) as a constraint.
  bool flow_constraint = true;
  std::optional<Field> field;  ///< default: bounding box of all runs' (mu_pp, mu_r)
};

/// One observable at one opening for one CED.
struct ResponseResult {
  double slot_width_m = 0;
  Target target;
  bool has_data = false;  ///< false: no ok run with a finite value; not a constraint
  std::string surface;    ///< "bilinear", "rbf-tps", "constant"
  size_t n_points = 0;    ///< distinct (mu_pp, mu_r) points fitted
  size_t n_nan = 0;       ///< ok runs whose value is NaN (not fitted)
  double loo_rms = 0, loo_max = 0;  ///< thin-plate RBF LOO residuals, unit of the observable; NaN if < 4 points
  Raster raster;
  Mask band;
  double band_area = 0;  ///< mu_pp * mu_r units
};

/// Arching indicator (1 = arching) at one opening; constraint region: P >= 0.5 if the experiment arched, else < 0.5.
struct ArchingResult {
  double slot_width_m = 0;
  bool arched_in_experiment = false;
  bool constraint = false;  ///< used in the overlap
  bool has_data = false;
  std::string surface;
  Raster probability;
  Mask region;  ///< the constraint region (arching or flowing cells)
  double region_area = 0;
};

struct ObservableError {
  std::string name;  ///< e.g. "mass_loss_kg@0.12"
  double sim = 0, meas = 0, rel_error = 0;  ///< rel_error = (sim - meas) / |meas|
};

struct BestPoint {
  bool found = false;
  double friction_pp = 0, rolling_friction = 0;
  double rms_rel_error = 0;  ///< RMS over the used targets of (sim - meas) / |meas|
  bool in_overlap = false;
  bool restricted_to_flow_state = false;  ///< searched only where the arching constraints hold
  std::vector<ObservableError> errors;
};

enum class OverlapVerdict { empty, unique, ambiguous };
const char* to_string(OverlapVerdict v);

struct CedResult {
  double ced_j_m3 = 0, aed_j_m3 = 0;
  size_t n_runs = 0, n_ok = 0, n_unstable = 0, n_failed = 0;
  std::vector<std::string> masked_ids;  ///< unstable and failed runs, excluded from fitting
  std::vector<ResponseResult> responses;
  std::vector<ArchingResult> arching;
  Mask overlap;
  double overlap_area = 0, overlap_fraction = 0;
  int parts = 0;
  OverlapVerdict verdict = OverlapVerdict::empty;
  BestPoint best;
  std::vector<std::string> warnings;
};

struct IsoResult {
  Field field;
  IsoOptions options;
  Measurements measurements;
  std::vector<CedResult> ceds;  ///< ascending CED
};

/// Runs the analysis. Throws InputError when the table has no row at a measured opening at all.
IsoResult analyse(const std::vector<RunRecord>& runs, const Measurements& m, const IsoOptions& o);

/// Simulated value of an observable for a record (angles: mean of left and right).
double observable_value(const RunRecord& r, Observable o);

}  // namespace dd::calib
