#pragma once
/// The discrepancy loop (docs/diagnose.md): what the best base-model fit gets wrong, which candidate extension
/// of the contact model explains it, and how much the extension lowers the held-out error.
///
/// Data flow: measurement file + base sweep (dem-sweep folders) -> base surrogate (multilinear on the sweep's grid,
/// or a GP emulator over any design: base_surrogate.hpp) -> base fit -> noise runs at the base optimum (seed
/// scatter) -> one small sweep per candidate at the base optimum (its extra parameter) -> leave-one-opening-out
/// fits of base and extended models -> confirmation runs at the fitted points of the held-out openings -> named
/// cause (or none) -> report.md, report.json, figure.
#include <map>
#include <string>
#include <vector>

#include "calib/diagnose/base_surrogate.hpp"
#include "calib/sweep/runner.hpp"
#include "calib/table/angles_bridge.hpp"
#include "calib/table/measurements.hpp"

namespace dd::calib {

/// One candidate extension: a case key whose value `base` reproduces the base model, and the levels tried.
struct Candidate {
  std::string name;         ///< e.g. "wall_adhesion"
  std::string description;  ///< one line for the report
  std::string key;          ///< case key of its strength parameter, e.g. "walls.aed_j_m3"
  std::string unit;         ///< unit of the strength parameter, e.g. "J/m3"
  /// Value that gives the base model: a number, or "=KEY" for "the value of base parameter KEY" (AED = CED).
  std::string base;
  std::vector<double> levels;            ///< strengths swept at the base optimum
  std::map<std::string, std::string> on;  ///< further case keys that switch the extension on (model names)
  /// A base key the effect is proportional to (e.g. the rolling limit's w F_coh grows with the CED): the delta
  /// measured at the centre is scaled by value / centre value when the fit moves that key. Empty: not scaled.
  std::string scale_with;
  double synth_lo = 0, synth_hi = 0;     ///< strength range drawn by the synthetic-data generator
};

/// An effect outside the candidates (docs/diagnose.md "Out-of-family effects"): case keys that change the truth of
/// synthetic data in a way no candidate models (e.g. another wall friction, CDT rolling instead of EPSD2). The
/// diagnosis of such data must not name a candidate.
struct OutOfFamily {
  std::string name;                        ///< e.g. "wall_friction"
  std::string description;                 ///< one line for truth.toml
  std::map<std::string, std::string> set;  ///< case keys added to the [synth] truth, e.g. walls.friction = 0.8
};

/// How a candidate's change of an angle (shear, AOR) is estimated over the openings ([delta] angles).
enum class AngleDelta {
  per_opening,  ///< from the paired runs at each opening alone
  mean,         ///< the mean over the openings, at every opening
  linear,       ///< a least-squares line in the slot width through the per-opening values
};

struct DiagnoseConfig {
  std::string source;
  std::string base_case;                 ///< absolute path
  std::vector<int> noise_seeds{11, 12, 13};  ///< repeated runs at the base optimum (noise, and the delta base)
  std::vector<int> delta_seeds{11};      ///< seeds of the candidate sweeps (a subset of noise_seeds: paired runs)
  std::vector<int> confirm_seeds{21, 22};    ///< runs at the fitted points of the held-out openings
  double min_base_error = 1.5;  ///< base held-out RMS error (noise units) below which nothing is named
  double min_rel_gain = 0.3;    ///< named only if the penalised extended error <= (1 - this) x base error ...
  double min_abs_gain = 1.0;    ///< ... and lower by at least this many noise units (confirmed) ...
  double min_abs_gain_surrogate = 1.0;  ///< ... and this many in the surrogate (default: min_abs_gain)
  double min_rel_gain_surrogate = 0.3;  ///< the relative cut asked of the surrogate (default: min_rel_gain)
  double rel_noise_floor = 0.02;  ///< error scale at least this fraction of |measured| (mass) ...
  double abs_noise_floor_deg = 0.5;  ///< ... or this many degrees (angles)
  AngleDelta angle_delta = AngleDelta::per_opening;
  SurrogateOptions surrogate;  ///< [surrogate]: the base model's surrogate (grid surface or GP emulator)
  int confirm_top = 1;  ///< how many of the best-ranked candidates the confirmation runs test ([decision])
  /// Seed scatter in the confirmed errors' sigma ([decision] confirm_scatter): `base_optimum` (the noise runs', for
  /// every model) or `own_runs` (each model's own confirmation runs, pooled per observable).
  bool confirm_own_scatter = false;
  /// The sigma of a confirmed held-out value ([decision] confirm_sigma): `noise` (measurement and run scatter) or
  /// `with_fit` (plus the variance of the base fold fit's prediction there, for every model: a right base model
  /// extrapolated from two openings is then off by about 1).
  bool confirm_sigma_with_fit = false;
  AngleOptions angles;
  std::vector<Candidate> candidates;
  std::vector<OutOfFamily> out_of_family;  ///< [[out_of_family]]: effects `synth --out-of-family` can hide
  // Synthetic data ([synth]): the hidden truth's base parameters, repetitions and measurement noise.
  std::map<std::string, std::string> truth;
  std::vector<int> synth_seeds{101, 102, 103};
  double synth_mass_noise_rel = 0.03;   ///< 1-sigma relative noise added to each repetition's mass loss
  double synth_angle_noise_deg = 1.0;   ///< 1-sigma noise added to each repetition's angles, deg
  double synth_rate_noise_rel = 0.05;   ///< 1-sigma relative noise added to each repetition's flow rate
};

/// Parses a diagnosis file (docs/diagnose.md "Diagnosis file"). Throws InputError naming file and key.
DiagnoseConfig read_diagnose_config(const std::string& path);

/// One measured value the diagnosis compares against.
struct Datum {
  size_t opening = 0;        ///< index into the measurement's openings
  double slot_width_m = 0;
  Observable observable = Observable::mass_loss;
  double measured = 0;
  double half_width = 0;     ///< tolerance band (+-10 % by default)
  /// Error scales: the standard error of (n-seed mean prediction - measured mean),
  /// sqrt(rep_scatter^2 / reps + s_sim^2 / n), floored; s_sim is the seed scatter at the base optimum. `sigma`
  /// has n = seeds per base-sweep node (the surrogate), `sigma_confirm` n = confirmation seeds.
  double sigma = 0;
  double sigma_confirm = 0;
  double sigma_noise_mean = 0;     ///< the same for the mean of the noise runs (n = noise seeds)
  double rep_var_of_mean = 0;       ///< rep_scatter^2 / reps: the measured mean's variance (0 without rep_std)
  double rep_scatter = 0;           ///< measured repetition scatter, pooled per observable over the openings
  bool rep_scatter_pooled = false;  ///< false: the file gives no rep_std (the measurement term is 0)
  SurrogateLoo surrogate_loo;       ///< gp: the leave-one-out check of this datum's base surrogate
  std::string label() const;  ///< "mass_loss_kg@0.05"
};

/// A fit of one model to a subset of the data.
struct ModelFit {
  std::map<std::string, double> params;  ///< base keys (and the candidate key)
  std::vector<double> predicted;         ///< per datum (all data, not only the fitted ones)
  double chi2 = 0;                       ///< sum over the fitted data of ((pred - meas) / sigma)^2
};

struct FoldResult {
  size_t held_out = 0;  ///< opening index
  ModelFit fit;
  std::vector<size_t> test;  ///< datum indices of the held-out opening
  std::vector<double> confirmed;  ///< mean of the confirmation runs per test datum (NaN when not run)
  std::vector<double> confirmed_sigma;  ///< error scale of each confirmed value (the model's own with own_runs;
                                        ///< plus the base fold fit's prediction variance with confirm_sigma with_fit)
};

struct CandidateResult {
  Candidate candidate;
  double base_value = 0;                 ///< strength that gives the base model at the delta's centre
  std::map<std::string, double> centre;  ///< base parameters where the (last) delta was measured
  int rounds = 1;                        ///< 2 when the round-2 delta (at the round-1 optimum) predicted better
  std::vector<std::vector<double>> delta;  ///< [level][datum] response change at `centre`
  ModelFit all_data;                     ///< fitted to every opening
  std::vector<FoldResult> folds;
  double heldout_error = 0;              ///< RMS over held-out data, noise units (surrogate)
  double penalised_error = 0;            ///< heldout_error x sqrt(n_train / (n_train - 1))
  double confirmed_error = -1;           ///< from confirmation runs; < 0 when not confirmed
  std::map<std::string, double> confirm_scatter;  ///< own_runs: pooled seed scatter per observable key (relative
                                                  ///< for mass loss and flow rate, deg for angles)
  double gain_pct = 0;                   ///< (base - penalised) / base x 100
  int rank = 0;  ///< 1 = lowest penalised error: the order in which confirm_top picks the candidates to confirm
};

/// What a diagnosis finds (docs/diagnose.md "Method" 6).
enum class Finding {
  explained,    ///< the base model misfits beyond the noise and a candidate explains it (named)
  unexplained,  ///< the base model misfits beyond the noise, but no candidate passes the cuts
  consistent,   ///< the base model's misfit is within the noise: nothing to explain
};
const char* to_string(Finding f);  ///< "explained", "unexplained" or "consistent"

struct Diagnosis {
  std::string measurements_file, config_file;
  std::vector<std::string> base_sweep_dirs;  ///< the base sweep's folders (several merged: kind gp)
  SurrogateOptions surrogate;                ///< the base surrogate used
  size_t base_runs = 0;                      ///< runs of the base design (every folder)
  std::vector<std::string> base_keys;    ///< parameters of the base sweep (its varying keys)
  std::map<std::string, std::vector<double>> base_axes;
  std::map<std::string, std::string> tied;  ///< key -> key it equals in the base sweep (AED = CED)
  std::map<std::string, std::string> fixed;  ///< keys constant over the base sweep
  std::vector<double> openings_m;
  std::vector<Datum> data;
  std::vector<std::string> dropped;      ///< targets left out, with the reason
  std::map<std::string, double> optimum;  ///< base optimum (bands as scales): the noise runs and deltas are here
  AngleDelta angle_delta = AngleDelta::per_opening;  ///< how the candidates' angle changes were estimated
  ModelFit base_all;                     ///< base model refitted to every opening with the noise scales
  std::vector<double> noise_mean, noise_std;  ///< per datum, from the noise runs at the base optimum
  int base_seeds_per_node = 1;  ///< the surrogate's n: seeds per grid node, or (gp) the fewest runs at one point
  int confirm_seeds_per_point = 1;            ///< seeds averaged per confirmation point (the confirmed n)
  std::vector<double> surrogate_at_optimum;   ///< base surrogate at the optimum (vs noise_mean: surrogate error)
  std::vector<FoldResult> base_folds;
  double base_heldout_error = 0;
  double base_confirmed_error = -1;
  bool confirm_sigma_with_fit = false;    ///< confirmed errors' sigma adds the base fold fits' prediction variance
  std::map<std::string, double> base_confirm_scatter;  ///< own_runs: as CandidateResult::confirm_scatter
  bool confirm_own_scatter = false;      ///< confirmed errors in units of each model's own seed scatter
  int confirmed_candidates = 1;          ///< how many best-ranked candidates were confirmed
  std::vector<std::string> pattern;      ///< sentences: what the base fit gets wrong
  std::vector<CandidateResult> candidates;
  std::string named_cause = "none";     ///< the candidate's name when explained, else "none"
  Finding finding = Finding::consistent;
  std::string verdict;                   ///< one paragraph: why this cause (or none)
  int best_candidate = -1;  ///< the candidate the decision tested (lowest confirmed error of the confirmed), -1 none
  double gain_pct = 0;                   ///< confirmed held-out error cut of the named cause, %
  int solver_runs = 0;                   ///< runs started by this call (0 when everything was resumed)
};

struct DiagnoseInputs {
  std::string config_file, measurements_file;
  std::vector<std::string> base_sweep_dirs;  ///< one dem-sweep folder, or (kind gp) several merged into one design
  std::string out_dir;
  RunOptions run;
};

/// Replaces a candidate's per-datum change of each angle observable (shear, AOR) by its mean over the openings or
/// a least-squares line in the slot width (`mode`), using only data with `has_value`; other data and observables
/// are left alone, and so is an angle with fewer than two openings with a value (docs/diagnose.md "Method").
const char* to_string(AngleDelta a);  ///< "per_opening", "mean" or "linear" (the diagnosis file's words)
void pool_angle_delta(const std::vector<Datum>& data, AngleDelta mode, const std::vector<bool>& has_value,
                      std::vector<double>& delta);

/// Runs the loop; resumable (finished runs in OUT/<stage>/runs are reused). Writes OUT/report.md,
/// OUT/report.json and OUT/heldout_errors.{png,svg}. Throws InputError, dd::IoError,
/// dd::Interrupted (a stop signal) or RunError (runs).
Diagnosis diagnose(const DiagnoseInputs& in);

/// The decision rule (docs/diagnose.md "Method" 5 and 6), the last stages of diagnose(), on their own for tests.
/// Whether candidate `c` cuts the base's surrogate held-out error `base_surrogate` enough: penalised error
/// <= (1 - min_rel_gain_surrogate) x base and lower by at least min_abs_gain_surrogate.
bool surrogate_cut(const CandidateResult& c, double base_surrogate, const DiagnoseConfig& cfg);
/// The candidate the decision tests, among `confirmed` (indices into `candidates`, best-ranked first, not
/// empty): of those whose surrogate shows the cut, the lowest confirmed error; the first-ranked when none does.
size_t candidate_to_test(const std::vector<CandidateResult>& candidates, const std::vector<size_t>& confirmed,
                         double base_surrogate, const DiagnoseConfig& cfg);
struct Verdict {
  Finding finding = Finding::consistent;
  std::string named_cause;  ///< the candidate's name when explained, else "none"
  double gain_pct = 0;      ///< the confirmed cut when named, %
  std::string text;         ///< one sentence with the errors and the thresholds
};
/// A cause is named (explained) when the base's confirmed error is at least min_base_error, `best` shows the
/// surrogate cut, and its confirmed error is <= (1 - min_rel_gain) x the base's and lower by at least min_abs_gain.
/// Otherwise the finding is unexplained when the base's confirmed error is at least min_base_error, consistent
/// when it is below (or not finite).
Verdict decide_cause(const CandidateResult& best, double base_surrogate, double base_confirmed,
                     const DiagnoseConfig& cfg);

/// Synthetic "measured" data: the truth of the config's [synth] table plus one candidate at a strength drawn from
/// `seed` (both uniform), or nothing (`null_model`), or the case keys of `out_of_family` (no candidate); run at
/// every opening of `openings_m` with each synth seed, plus measurement noise. Writes OUT/measured.toml (the
/// pipeline's input) and OUT/truth.toml (hidden).
struct SynthResult {
  std::string candidate = "none";  ///< the hidden candidate, "none" or "out_of_family:NAME"
  double strength = 0;
  std::string measured_file, truth_file;
};
/// The hidden effect of `seed`: a candidate drawn uniformly among those with a synth_range, and a strength uniform
/// in it (3 significant digits). Consumes the first two numbers of the generator `synthesize` seeds with `seed`.
SynthResult draw_hidden_effect(const DiagnoseConfig& c, std::uint64_t seed);
/// The [[out_of_family]] entry `name`; InputError naming the file and the names allowed when there is none.
const OutOfFamily& find_out_of_family(const DiagnoseConfig& c, const std::string& name);
/// `out_of_family` non-null: its keys join the truth and no candidate is hidden (null_model must then be false).
/// The measurement noise of null and out-of-family data of one seed is the same draw.
SynthResult synthesize(const DiagnoseConfig& c, const std::vector<double>& openings_m, std::uint64_t seed,
                       bool null_model, const OutOfFamily* out_of_family, const std::string& out_dir,
                       const RunOptions& run);

/// Writes report.md, report.json and the figure into `dir` (each via a .part file and a rename).
void write_diagnosis(const Diagnosis& d, const std::string& dir);

}  // namespace dd::calib
