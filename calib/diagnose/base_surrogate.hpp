#pragma once
/// The base sweep of the discrepancy loop and the base model's surrogate of each datum (docs/diagnose.md "Inputs"
/// and "Method" 1): a multilinear surface on a full grid (`[surrogate] kind = "grid"`), or a Gaussian-process
/// emulator (calib/calibrate/gp.hpp) over any design, one or several dem-sweep folders merged (`kind = "gp"`).
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "calib/calibrate/gp.hpp"
#include "calib/table/measurements.hpp"
#include "calib/table/results_table.hpp"

namespace dd::calib {

enum class SurrogateKind { grid, gp };
const char* to_string(SurrogateKind k);  ///< "grid" or "gp" (the diagnosis file's words)

/// The diagnosis file's [surrogate] table.
struct SurrogateOptions {
  SurrogateKind kind = SurrogateKind::grid;
  GpMean mean = GpMean::linear;          ///< gp: regression basis of the mean
  GpKernel kernel = GpKernel::matern52;  ///< gp: correlation kernel
  /// gp: base keys scaled by log10 to the unit cube (values > 0 over the design; check_log_keys), others linearly.
  std::vector<std::string> log_keys;
};

/// The base sweep: the keys that vary (the fit's parameters), their distinct values, ties, fixed keys and runs.
struct BaseSweep {
  std::vector<std::string> dirs;          ///< the dem-sweep folders, merged in this order
  std::vector<std::string> keys;
  std::vector<std::vector<double>> axes;  ///< distinct values of each key, sorted (a grid's axes; lo, hi = ends)
  std::map<std::string, std::string> tied, fixed;
  std::vector<double> openings;
  std::vector<RunRecord> records;
  std::vector<std::map<std::string, double>> params;  ///< per record
  /// The surrogate's n (docs/diagnose.md "Method"). Grid: distinct run.seed values (each node has every seed).
  /// Gp: the fewest runs at one point of the design (the same keys at one opening; runs that differ only in
  /// run.seed are replicates).
  int seeds_per_node = 1;
};

/// Reads the base sweep from one dem-sweep folder (manifest.csv, results.csv) or, for kind gp, several merged
/// into one design: every folder must vary the same keys with the same ties and fixed values; a folder of one
/// point (a calibration's confirmation runs) only has to agree with the others' ties and fixed values. Kind grid
/// takes one folder and refuses a design that is not a full grid. Throws InputError naming the folder(s).
BaseSweep read_base_sweep(const std::vector<std::string>& dirs, SurrogateKind kind);

/// Refuses `so.log_keys` (InputError naming the diagnosis file `config_file` and the key): a name that is not a
/// varying key of `b` (the error lists them), or a key with a value <= 0 in the design.
void check_log_keys(const BaseSweep& b, const SurrogateOptions& so, const std::string& config_file);

/// Leave-one-out check of a GP surrogate (Gp::loo, over the runs it was fitted to).
struct SurrogateLoo {
  int runs = 0;  ///< runs the GP was fitted to (0: no GP)
  double rms_z = std::numeric_limits<double>::quiet_NaN();     ///< RMS of the standardised LOO errors
  double within_2 = std::numeric_limits<double>::quiet_NaN();  ///< fraction of them within +-2
};

/// The base model's response of one datum (observable at an opening) over the base keys.
class DatumSurface {
 public:
  virtual ~DatumSurface() = default;
  /// `x`: one value per key of BaseSweep::keys, in the keys' own units (further entries are ignored).
  virtual double eval(const std::vector<double>& x) const = 0;
};

/// The surrogate of observable `o` at opening `slot`: the grid surface (means over the seeds at each node) or a
/// GP fitted to every ok run with a finite value there (the mean of the latent response as the prediction, inputs
/// scaled to the unit cube over the axes' ends, by log10 for `so.log_keys`, checked by check_log_keys). nullptr
/// with `why` when the datum must be left out; `loo` (gp) gets the LOO check.
std::unique_ptr<DatumSurface> datum_surface(const BaseSweep& b, double slot, Observable o,
                                            const SurrogateOptions& so, std::string& why, SurrogateLoo* loo = nullptr);

// Helpers the loop shares with the surrogates.
bool same_opening(double a, double b);
/// Observable `o` of an ok run; NaN for a run that is not ok.
double value_of(const RunRecord& r, Observable o);
/// Mean of the finite values (NaN when none); `n` gets their count.
double mean_finite(const std::vector<double>& v, size_t* n = nullptr);
/// `s` as a number; InputError naming `file` and `key` when it is not one.
double to_number(const std::string& s, const std::string& file, const std::string& key);

}  // namespace dd::calib
