// Synthetic "measured" data for the tests of the discrepancy loop: the solver with a hidden effect (or none), three
// repetitions per opening, and measurement noise on each repetition.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "calib/diagnose/diagnose.hpp"
#include "calib/errors.hpp"
#include "calib/surface/iso.hpp"
#include "calib/sweep/collect.hpp"
#include "calib/sweep/design.hpp"
#include "calib/sweep/manifest.hpp"
#include "calib/table/text_out.hpp"

namespace dd::calib {

namespace fs = std::filesystem;

namespace {

/// Uniform in [0, 1) from the top 53 bits: the same numbers on every standard library (unlike the distributions).
double uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

/// Standard normal by Box-Muller, for the same reason.
double normal(std::mt19937_64& rng) {
  const double u1 = 1.0 - uniform(rng), u2 = uniform(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

/// A case value as TOML: numbers and booleans as they are, anything else (a model name) quoted.
std::string toml_value(const std::string& v) {
  if (v == "true" || v == "false") return v;
  char* end = nullptr;
  std::strtod(v.c_str(), &end);
  if (!v.empty() && *end == '\0') return v;
  return "\"" + v + "\"";
}

}  // namespace

SynthResult draw_hidden_effect(const DiagnoseConfig& c, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  // Only candidates with a synth_range can be hidden: the others stay rivals in the diagnosis (e.g. one whose
  // effect the base model absorbs at every plausible strength, docs/diagnose.md).
  std::vector<const Candidate*> drawable;
  for (const auto& cand : c.candidates)
    if (cand.synth_hi > 0 || cand.synth_lo > 0) drawable.push_back(&cand);
  if (drawable.empty()) throw InputError(c.source, "no candidate has a synth_range: nothing to hide");
  const Candidate* hidden = drawable[static_cast<size_t>(rng() % drawable.size())];
  const double u = uniform(rng);
  SynthResult res;
  res.candidate = hidden->name;
  // Three significant digits: the strength is a readable case value.
  const double s = hidden->synth_lo + u * (hidden->synth_hi - hidden->synth_lo);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", s);
  res.strength = std::strtod(buf, nullptr);
  return res;
}

SynthResult synthesize(const DiagnoseConfig& c, const std::vector<double>& openings_m, std::uint64_t seed,
                       bool null_model, const OutOfFamily* out_of_family, const std::string& out_dir,
                       const RunOptions& run) {
  if (c.truth.empty()) throw InputError(c.source, "[synth] truth = { ... } is needed to generate data");
  if (openings_m.empty()) throw InputError(c.source, "no openings given for the synthetic data");
  if (null_model && out_of_family)
    throw InputError(c.source, "null data and an out-of-family effect exclude each other");
  std::mt19937_64 rng(seed);
  SynthResult res;
  const Candidate* hidden = nullptr;
  Assignment truth = c.truth;
  if (out_of_family) {
    res.candidate = "out_of_family:" + out_of_family->name;
    for (const auto& [k, v] : out_of_family->set) truth[k] = v;
  } else if (!null_model) {
    res = draw_hidden_effect(c, seed);
    for (const auto& cand : c.candidates)
      if (cand.name == res.candidate) hidden = &cand;
  }
  // Past the draw's numbers (one without a drawn candidate): the noise stream follows, so null and out-of-family
  // data of one seed carry the same noise.
  rng.discard(hidden ? 2 : 1);
  std::vector<PlannedRun> runs;
  for (double slot : openings_m)
    for (int s : c.synth_seeds) {
      Assignment a = truth;
      a["apparatus.slot_width_m"] = value_text(slot);
      a["run.seed"] = std::to_string(s);
      if (hidden) {
        for (const auto& [k, v] : hidden->on) a[k] = v;
        a[hidden->key] = value_text(res.strength);
      }
      runs.push_back({run_id_of(a), a});
    }
  fs::create_directories(out_dir);
  const Manifest m = plan_rows(c.base_case, runs, (fs::path(out_dir) / "runs").string(), c.source);
  if (run.progress)
    std::fprintf(stderr, "dem-synth: %s strength %g: %zu runs\n", res.candidate.c_str(), res.strength, runs.size());
  const SweepSummary sum = run_sweep(m, run);
  if (sum.failed) throw RunError("synthetic data: " + std::to_string(sum.failed) + " run(s) failed (see " + m.dir + "/logs)");
  const auto recs = collect_to_csv(m, c.angles);

  std::ostringstream t;
  t << "# SYNTHETIC measurements written by `dem-diagnose synth` (seed " << seed << "). Hidden truth in truth.toml.\n"
    << "# " << c.synth_seeds.size() << " repetitions per opening; noise per repetition: mass loss "
    << 100 * c.synth_mass_noise_rel << " % (1 sigma), flow rate " << 100 * c.synth_rate_noise_rel << " %, angles "
    << c.synth_angle_noise_deg << " deg.\n\n"
    << "[band]\nrel_tol = 0.10\n";
  const size_t nrep = c.synth_seeds.size();
  for (size_t o = 0; o < openings_m.size(); ++o) {
    bool all_arched = true;
    for (size_t r = 0; r < nrep; ++r) all_arched &= recs[o * nrep + r].arching;
    t << "\n[[opening]]\nslot_width_m = " << value_text(openings_m[o]) << "\narched = " << (all_arched ? "true" : "false")
      << "\n";
    for (Observable ob : kObservables) {
      std::vector<double> v;
      for (size_t r = 0; r < nrep; ++r) {
        const RunRecord& rec = recs[o * nrep + r];
        const double x = rec.status == RunStatus::ok ? observable_value(rec, ob) : NAN;
        const double noisy = ob == Observable::mass_loss ? x * (1 + c.synth_mass_noise_rel * normal(rng))
                             : ob == Observable::flow_rate ? x * (1 + c.synth_rate_noise_rel * normal(rng))
                                                           : x + c.synth_angle_noise_deg * normal(rng);
        v.push_back(noisy);
      }
      bool finite = true;
      double mean = 0;
      for (double x : v) { finite &= std::isfinite(x); mean += x / static_cast<double>(nrep); }
      if (!finite) {
        t << "# " << key_of(ob) << ": not measurable in every repetition, left out\n";
        continue;
      }
      double var = 0;
      for (double x : v) var += (x - mean) * (x - mean);
      const double sd = nrep > 1 ? std::sqrt(var / static_cast<double>(nrep - 1)) : 0.0;
      char buf[160];
      std::snprintf(buf, sizeof buf, "%s = { mean = %.6g, rep_std = %.4g, reps = %zu }\n", key_of(ob), mean, sd, nrep);
      t << buf;
    }
  }
  res.measured_file = (fs::path(out_dir) / "measured.toml").string();
  res.truth_file = (fs::path(out_dir) / "truth.toml").string();
  dd::io::OutputSet outputs;  // the data and its hidden truth together or not at all
  write_text_atomic(res.measured_file, t.str(), &outputs);
  std::ostringstream tr;
  tr << "# Hidden truth of " << res.measured_file << " (not for the pipeline)\nseed = " << seed << "\ncandidate = \""
     << res.candidate << "\"\n";
  if (hidden) tr << "key = \"" << hidden->key << "\"\nstrength = " << value_text(res.strength) << "\n";
  // JSON's string escapes are valid TOML.
  if (out_of_family) tr << "description = " << json_quote(out_of_family->description) << "\n";
  tr << "[truth]\n";
  for (const auto& [k, v] : c.truth) tr << "\"" << k << "\" = " << toml_value(v) << "\n";
  if (out_of_family) {
    tr << "[out_of_family]\n";
    for (const auto& [k, v] : out_of_family->set) tr << "\"" << k << "\" = " << toml_value(v) << "\n";
  }
  write_text_atomic(res.truth_file, tr.str(), &outputs);
  commit_outputs(outputs);
  return res;
}

}  // namespace dd::calib
