// Report of the discrepancy loop: Markdown for people, JSON for programs, and a bar chart of the held-out error
// per observable before (base) and after (best candidate).
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "calib/diagnose/diagnose.hpp"
#include "calib/errors.hpp"
#include "calib/plot/plot_canvas.hpp"
#include "calib/sweep/design.hpp"
#include "calib/table/text_out.hpp"

namespace dd::calib {

namespace fs = std::filesystem;

namespace {

std::string fmt(double v, const char* f = "%.3g") {
  if (!std::isfinite(v)) return "n/a";
  char buf[32];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string params_json(const std::map<std::string, double>& p) {
  std::string s = "{";
  for (const auto& [k, v] : p) s += (s.size() > 1 ? ", " : "") + json_quote(k) + ": " + json_num(v);
  return s + "}";
}

std::string params_text(const std::map<std::string, double>& p) {
  std::string s;
  for (const auto& [k, v] : p) s += (s.empty() ? "" : ", ") + k + " = " + value_text(v);
  return s;
}

/// Held-out |residual| per datum (noise units) of a set of folds, confirmed values when present.
std::vector<double> heldout_abs(const Diagnosis& d, const std::vector<FoldResult>& folds) {
  std::vector<double> out(d.data.size(), NAN);
  for (const auto& f : folds)
    for (size_t j = 0; j < f.test.size(); ++j) {
      const size_t i = f.test[j];
      const bool conf = j < f.confirmed.size() && std::isfinite(f.confirmed[j]);
      const double p = conf ? f.confirmed[j] : f.fit.predicted[i];
      out[i] = std::abs(p - d.data[i].measured) / (conf ? f.confirmed_sigma[j] : d.data[i].sigma);
    }
  return out;
}

void plot_errors(const Diagnosis& d, const std::string& base, dd::io::OutputSet* outputs) {
  using namespace plot;
  const CandidateResult* c = d.best_candidate >= 0 ? &d.candidates[static_cast<size_t>(d.best_candidate)] : nullptr;
  const auto e0 = heldout_abs(d, d.base_folds);
  const auto e1 = c ? heldout_abs(d, c->folds) : std::vector<double>(d.data.size(), NAN);
  double ymax = 1.5;
  for (size_t i = 0; i < d.data.size(); ++i) {
    if (std::isfinite(e0[i])) ymax = std::max(ymax, e0[i]);
    if (std::isfinite(e1[i])) ymax = std::max(ymax, e1[i]);
  }
  ymax *= 1.15;
  Frame f;
  f.width = std::max(520.0, 150.0 + 80.0 * static_cast<double>(d.data.size()));
  f.height = 440;
  f.left = 70;
  f.right = 30;
  f.top = 60;
  f.bottom = 110;
  render(base, f, [&](cairo_t* cr) {
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    const double x0 = f.left, y0 = f.height - f.bottom, w = f.plot_w(), h = f.plot_h();
    auto py = [&](double v) { return y0 - v / ymax * h; };
    set_font(cr, 13, true);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, "held-out error per observable (confirmation runs), noise units", x0 + w / 2, 22, 0.5, 0.5);
    set_font(cr, 11);
    text(cr, "named cause: " + d.named_cause, x0 + w / 2, 40, 0.5, 0.5);
    // Grid and y ticks.
    for (double t : nice_ticks(0, ymax, 5)) {
      if (t > ymax) continue;
      cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
      cairo_set_line_width(cr, 1);
      cairo_move_to(cr, x0, py(t));
      cairo_line_to(cr, x0 + w, py(t));
      cairo_stroke(cr);
      cairo_set_source_rgb(cr, 0, 0, 0);
      text(cr, tick_label(t, 0.5), x0 - 6, py(t), 1, 0.5);
    }
    // Noise level.
    cairo_set_source_rgb(cr, 0.4, 0.4, 0.4);
    const double dash[] = {5, 4};
    cairo_set_dash(cr, dash, 2, 0);
    cairo_move_to(cr, x0, py(1));
    cairo_line_to(cr, x0 + w, py(1));
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    text(cr, "noise level", x0 + 4, py(1) - 3, 0, 0);
    const double slot = w / static_cast<double>(d.data.size());
    const Rgb cb{0.80, 0.33, 0.20}, cc{0.16, 0.47, 0.71};
    for (size_t i = 0; i < d.data.size(); ++i) {
      const double cx = x0 + slot * (static_cast<double>(i) + 0.5), bw = slot * 0.32;
      for (int m = 0; m < 2; ++m) {
        const double v = m == 0 ? e0[i] : e1[i];
        if (!std::isfinite(v)) continue;
        const Rgb col = m == 0 ? cb : cc;
        cairo_set_source_rgb(cr, col.r, col.g, col.b);
        const double bx = m == 0 ? cx - bw : cx;
        cairo_rectangle(cr, bx, py(v), bw, y0 - py(v));
        cairo_fill(cr);
      }
      cairo_set_source_rgb(cr, 0, 0, 0);
      cairo_save(cr);
      cairo_translate(cr, cx, y0 + 8);
      cairo_rotate(cr, -0.6);
      text(cr, d.data[i].label(), 0, 0, 1, 0.5);
      cairo_restore(cr);
    }
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1.2);
    cairo_move_to(cr, x0, y0 - h);
    cairo_line_to(cr, x0, y0);
    cairo_line_to(cr, x0 + w, y0);
    cairo_stroke(cr);
    // Legend inside the plot, top right.
    const std::string names[2] = {"base model", c ? "with " + c->candidate.name : "no candidate"};
    cairo_set_source_rgba(cr, 1, 1, 1, 0.85);  // keeps the legend readable over a tall bar
    cairo_rectangle(cr, x0 + w - 196, y0 - h + 2, 192, 42);
    cairo_fill(cr);
    for (int m = 0; m < 2; ++m) {
      const Rgb col = m == 0 ? cb : cc;
      const double ly = y0 - h + 14 + 18 * m;
      cairo_set_source_rgb(cr, col.r, col.g, col.b);
      cairo_rectangle(cr, x0 + w - 190, ly - 6, 12, 12);
      cairo_fill(cr);
      cairo_set_source_rgb(cr, 0, 0, 0);
      text(cr, names[m], x0 + w - 172, ly, 0, 0.5);
    }
  }, outputs);
}

bool is_gp(const Diagnosis& d) { return d.surrogate.kind == SurrogateKind::gp; }

/// Which of the GP's inputs are scaled by log10 (`surrogate.log_keys`); empty when all are linear.
std::string scaling_text(const SurrogateOptions& so) {
  if (so.log_keys.empty()) return "";
  std::string keys;
  for (const auto& k : so.log_keys) keys += (keys.empty() ? "`" : ", `") + k + "`";
  return " (by log10 for " + keys + ": `surrogate.log_keys`; the others linearly)";
}

/// What the base surrogate is, for the report's head.
std::string surrogate_text(const Diagnosis& d) {
  if (!is_gp(d)) return "multilinear surface on the base sweep's grid (`surrogate.kind = \"grid\"`)";
  return std::string("GP emulator over the base design (`surrogate.kind = \"gp\"`): ") + to_string(d.surrogate.mean) +
         " mean, " + to_string(d.surrogate.kernel) + " kernel, inputs scaled to [0, 1] over each key's range in the "
         "design" + scaling_text(d.surrogate) + ", nugget by maximum likelihood; the prediction is the mean of the "
         "latent response";
}

/// gp: the surrogate's fields of report.json after the kind.
std::string gp_json(const SurrogateOptions& so) {
  std::string keys;
  for (const auto& k : so.log_keys) keys += (keys.empty() ? "" : ", ") + json_quote(k);
  return ", \"mean\": " + json_quote(to_string(so.mean)) + ", \"kernel\": " + json_quote(to_string(so.kernel)) +
         ", \"log_keys\": [" + keys + "]";
}

/// gp: the leave-one-out table of each datum's surrogate.
void loo_table(const Diagnosis& d, std::ostream& md) {
  md << "\nLeave-one-out check of the GP surrogate: each base run at the datum's opening predicted from the others "
        "(standardised error z = (run - prediction) / its predictive sd, the nugget included); a calibrated "
        "emulator has an RMS z near 1 and about 95 % of z within +-2.\n\n"
        "| datum | runs | RMS z | within +-2 |\n|---|---|---|---|\n";
  for (const auto& x : d.data)
    md << "| " << x.label() << " | " << x.surrogate_loo.runs << " | " << fmt(x.surrogate_loo.rms_z, "%.2f") << " | "
       << fmt(100 * x.surrogate_loo.within_2, "%.0f") << " % |\n";
}

std::string loo_json(const SurrogateLoo& l) {
  return "{\"runs\": " + std::to_string(l.runs) + ", \"rms_z\": " + json_num(l.rms_z) +
         ", \"within_2\": " + json_num(l.within_2) + "}";
}

/// One sentence for people: what the finding means for the base model and the candidates.
std::string finding_sentence(const Diagnosis& d) {
  const std::string e0 = "confirmed held-out error " + fmt(d.base_confirmed_error, "%.2f") + " noise units";
  switch (d.finding) {
    case Finding::explained:
      return "The base model misfits the data beyond the noise (" + e0 + "), and the candidate " + d.named_cause +
             " explains the misfit.";
    case Finding::unexplained:
      return "The base model misfits the data beyond the noise (" + e0 +
             "), but no candidate extension explains it: the cause lies outside the candidates.";
    default:
      return "The base model fits the data within the noise (" + e0 +
             ", below the misfit threshold): there is nothing to explain.";
  }
}

}  // namespace

void write_diagnosis(const Diagnosis& d, const std::string& dir) {
  fs::create_directories(dir);
  const CandidateResult* best = d.best_candidate >= 0 ? &d.candidates[static_cast<size_t>(d.best_candidate)] : nullptr;
  // The candidates in rank order (lowest penalised error first), the order the confirmation picks them in.
  std::vector<const CandidateResult*> by_rank;
  for (const auto& c : d.candidates) by_rank.push_back(&c);
  std::stable_sort(by_rank.begin(), by_rank.end(),
                   [](const CandidateResult* a, const CandidateResult* b) { return a->rank < b->rank; });
  // Markdown.
  std::ostringstream md;
  md << "# Discrepancy diagnosis\n\n";
  md << "- measurements: `" << d.measurements_file << "`\n- base sweep: ";
  for (size_t k = 0; k < d.base_sweep_dirs.size(); ++k) md << (k ? ", " : "") << "`" << d.base_sweep_dirs[k] << "`";
  md << " (" << d.base_runs << (is_gp(d) ? " runs over " : " runs; grid over ");
  for (size_t k = 0; k < d.base_keys.size(); ++k) md << (k ? ", " : "") << "`" << d.base_keys[k] << "`";
  md << ")\n- base surrogate: " << surrogate_text(d) << "\n- diagnosis file: `" << d.config_file
     << "`\n- solver runs started by this call: " << d.solver_runs << "\n\n";
  md << "## Finding: **" << to_string(d.finding) << "**\n\n" << finding_sentence(d) << "\n\n";
  md << "## Named cause: **" << d.named_cause << "**\n\n" << d.verdict << "\n\n";
  md << "## What the best base fit gets wrong\n\n";
  md << "Base optimum (all openings, the +-band half-widths as error scales): " << params_text(d.optimum)
     << ". The table's simulated values are the mean of the noise runs there. Refitted with the noise scales: "
     << params_text(d.base_all.params) << ".\n\n";
  for (const auto& s : d.pattern) md << "- " << s << "\n";
  md << "\nNoise scales: sigma = sqrt(s_meas^2 / reps + s_sim^2 / n), the standard error of an n-seed mean prediction "
        "against the measured mean. s_meas is the measured repetition scatter pooled per observable over the openings "
        "(0 where the file gives no rep_std), s_sim the seed scatter of the noise runs; n = "
     << d.base_seeds_per_node
     << (is_gp(d) ? " (the fewest runs at one point of the base design: surrogate errors) or "
                  : " (seeds per base-sweep node: surrogate errors) or ")
     << d.confirm_seeds_per_point
     << " (confirmation seeds: confirmed errors); the table's error / noise uses n = the noise runs.\n";
  md << "\n| observable | measured | simulated (mean of noise runs) | relative error | within +-band | error / noise |"
        " seed scatter s_sim | repetition scatter s_meas | sigma (surrogate) | sigma (confirmed) |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n";
  for (size_t i = 0; i < d.data.size(); ++i) {
    const auto& x = d.data[i];
    const double sim = d.noise_mean[i];
    md << "| " << x.label() << " | " << fmt(x.measured, "%.4g") << " | " << fmt(sim, "%.4g") << " | "
       << fmt(100 * (sim - x.measured) / std::abs(x.measured), "%+.1f") << " % | "
       << (std::abs(sim - x.measured) <= x.half_width ? "yes" : "no") << " (+-" << fmt(x.half_width, "%.3g")
       << ") | " << fmt((sim - x.measured) / x.sigma_noise_mean, "%+.2f") << " | " << fmt(d.noise_std[i], "%.3g") << " | "
       << (x.rep_scatter_pooled ? fmt(x.rep_scatter, "%.3g") : std::string("-")) << " | " << fmt(x.sigma, "%.3g")
       << " | " << fmt(x.sigma_confirm, "%.3g") << " |\n";
  }
  if (!d.dropped.empty()) {
    md << "\nLeft out:\n";
    for (const auto& s : d.dropped) md << "- " << s << "\n";
  }
  md << "\n## Candidates\n\nHeld-out error: RMS over the held-out openings (fit on the others) of (simulated - "
        "measured) / sigma. Penalty for the extra parameter: x sqrt(n_train / (n_train - 1)). Rank: by penalised "
        "error, lowest first (the candidates are listed in this order). Angle changes (shear, "
        "AOR) of each level: "
     << (d.angle_delta == AngleDelta::mean     ? "the mean over the openings (`delta.angles = \"mean\"`)"
         : d.angle_delta == AngleDelta::linear ? "a line in the slot width over the openings (`delta.angles = \"linear\"`)"
                                               : "per opening")
     << ".\n\n";
  md << "Confirmed: the mean of " << d.confirm_seeds_per_point << " runs at each fold's fitted point on its held-out "
        "opening, for the base model and the " << d.confirmed_candidates << " best-ranked candidate(s); the decision "
        "tests the confirmed candidate with the lowest confirmed error among those whose surrogate shows the cut.\n\n";
  if (d.confirm_own_scatter && best) {
    md << "Confirmed errors are in units of each model's own seed scatter (`decision.confirm_scatter = "
          "\"own_runs\"`), pooled over its confirmation-stage runs:";
    for (int m = 0; m < 2; ++m) {
      md << (m ? "; " : " ") << (m ? best->candidate.name : std::string("base"));
      for (const auto& [k, v] : m ? best->confirm_scatter : d.base_confirm_scatter)
        md << " " << k << " " << fmt(v, k == std::string("mass_loss_kg") || k == std::string("flow_rate_kg_s")
                                            ? "%.3f" : "%.2f");
    }
    md << " (relative for mass loss and flow rate, deg for angles).\n\n";
  }
  if (d.confirm_sigma_with_fit)
    md << "Each confirmed value's sigma also carries the variance of the base fold fit's prediction there "
          "(`decision.confirm_sigma = \"with_fit\"`), the same for every model: a right base model extrapolated from "
          "the other openings is off by about 1 in these units.\n\n";
  auto confirmed_text = [&](double e) { return e < 0 ? std::string("not run") : fmt(e, "%.2f"); };
  md << "| model | rank | extra parameter (all openings) | held-out (surrogate) | penalised | confirmed | gain vs base "
        "|\n"
        "|---|---|---|---|---|---|---|\n";
  md << "| base | - | - | " << fmt(d.base_heldout_error, "%.2f") << " | - | "
     << confirmed_text(d.base_confirmed_error) << " | - |\n";
  for (const CandidateResult* cp : by_rank) {
    const CandidateResult& c = *cp;
    md << "| " << c.candidate.name << " | " << c.rank << " | "
       << c.candidate.key << " = " << value_text(c.all_data.params.at(c.candidate.key))
       << " " << c.candidate.unit << " (base " << value_text(c.base_value) << "; delta measured at " << params_text(c.centre)
       << (c.rounds > 1 ? ", round 2" : "") << ") | " << fmt(c.heldout_error, "%.2f")
       << " | " << fmt(c.penalised_error, "%.2f") << " | "
       << confirmed_text(c.confirmed_error) << " | "
       << fmt(c.gain_pct, "%+.0f") << " % (surrogate)";
    if (c.confirmed_error >= 0 && d.base_confirmed_error > 0)
      md << ", " << fmt(100 * (d.base_confirmed_error - c.confirmed_error) / d.base_confirmed_error, "%+.0f")
         << " % (confirmed)";
    md << " |\n";
  }
  md << "\n![held-out error per observable](heldout_errors.png)\n\n";
  md << "## Folds (held-out opening, fitted parameters)\n\n";
  for (size_t f = 0; f < d.base_folds.size(); ++f) {
    md << "- held out " << value_text(d.openings_m[d.base_folds[f].held_out]) << " m: base " << params_text(d.base_folds[f].fit.params);
    if (best) md << "; " << best->candidate.name << " " << params_text(best->folds[f].fit.params);
    md << "\n";
  }
  md << "\nSurrogate check at the base optimum (" << (is_gp(d) ? "GP mean" : "grid surface")
     << " vs mean of the noise runs):\n\n";
  for (size_t i = 0; i < d.data.size(); ++i)
    md << "- " << d.data[i].label() << ": " << fmt(d.surrogate_at_optimum[i], "%.4g") << " vs "
       << fmt(d.noise_mean[i], "%.4g") << " +- " << fmt(d.noise_std[i], "%.2g") << "\n";
  if (is_gp(d)) loo_table(d, md);
  dd::io::OutputSet outputs;  // report.md, report.json and the figure together or not at all
  write_text_atomic((fs::path(dir) / "report.md").string(), md.str(), &outputs);

  // JSON.
  std::ostringstream js;
  js << "{\n  \"finding\": " << json_quote(to_string(d.finding)) << ",\n  \"named_cause\": "
     << json_quote(d.named_cause) << ",\n  \"verdict\": " << json_quote(d.verdict)
     << ",\n  \"gain_pct\": " << json_num(d.gain_pct) << ",\n  \"solver_runs\": " << d.solver_runs
     << ",\n  \"angle_delta\": " << json_quote(to_string(d.angle_delta))
     << ",\n  \"surrogate\": {\"kind\": " << json_quote(to_string(d.surrogate.kind))
     << (is_gp(d) ? gp_json(d.surrogate) : std::string())
     << ", \"base_runs\": " << d.base_runs << ", \"seeds_per_node\": " << d.base_seeds_per_node
     << "},\n  \"base_sweeps\": [";
  for (size_t k = 0; k < d.base_sweep_dirs.size(); ++k) js << (k ? ", " : "") << json_quote(d.base_sweep_dirs[k]);
  js << "]"
     << ",\n  \"base\": {\"optimum\": " << params_json(d.optimum) << ", \"params\": " << params_json(d.base_all.params)
     << ", \"heldout_error\": "
     << json_num(d.base_heldout_error) << ", \"confirmed_error\": " << json_num(d.base_confirmed_error)
     << ", \"confirm_scatter\": " << params_json(d.base_confirm_scatter) << "},\n  \"confirm_scatter_mode\": "
     << json_quote(d.confirm_own_scatter ? "own_runs" : "base_optimum")
     << ",\n  \"confirm_sigma\": " << json_quote(d.confirm_sigma_with_fit ? "with_fit" : "noise")
     << ",\n  \"best_candidate\": "
     << (best ? json_quote(best->candidate.name) : std::string("null")) << ",\n  \"pattern\": [";
  for (size_t i = 0; i < d.pattern.size(); ++i) js << (i ? ", " : "") << json_quote(d.pattern[i]);
  js << "],\n  \"data\": [\n";
  for (size_t i = 0; i < d.data.size(); ++i) {
    const auto& x = d.data[i];
    js << "    {\"label\": " << json_quote(x.label()) << ", \"slot_width_m\": " << json_num(x.slot_width_m)
       << ", \"observable\": " << json_quote(key_of(x.observable)) << ", \"measured\": " << json_num(x.measured)
       << ", \"half_width\": " << json_num(x.half_width) << ", \"sigma\": " << json_num(x.sigma)
       << ", \"sigma_confirm\": " << json_num(x.sigma_confirm) << ", \"rep_scatter_pooled\": "
       << (x.rep_scatter_pooled ? json_num(x.rep_scatter) : std::string("null"))
       << ", \"simulated\": " << json_num(d.noise_mean[i]) << ", \"sim_seed_std\": " << json_num(d.noise_std[i])
       << ", \"rel_error\": " << json_num((d.noise_mean[i] - x.measured) / std::abs(x.measured))
       << ", \"within_tolerance\": " << (std::abs(d.noise_mean[i] - x.measured) <= x.half_width ? "true" : "false")
       << (is_gp(d) ? ", \"surrogate_loo\": " + loo_json(x.surrogate_loo) : std::string()) << "}"
       << (i + 1 < d.data.size() ? "," : "") << "\n";
  }
  js << "  ],\n  \"dropped\": [";
  for (size_t i = 0; i < d.dropped.size(); ++i) js << (i ? ", " : "") << json_quote(d.dropped[i]);
  js << "],\n  \"candidates\": [\n";
  for (size_t c = 0; c < d.candidates.size(); ++c) {
    const auto& k = *by_rank[c];
    js << "    {\"name\": " << json_quote(k.candidate.name) << ", \"rank\": " << k.rank
       << ", \"key\": " << json_quote(k.candidate.key)
       << ", \"base_value\": " << json_num(k.base_value) << ", \"params\": " << params_json(k.all_data.params)
       << ", \"delta_centre\": " << params_json(k.centre) << ", \"rounds\": " << k.rounds
       << ", \"heldout_error\": " << json_num(k.heldout_error) << ", \"penalised_error\": " << json_num(k.penalised_error)
       << ", \"confirmed_error\": " << (k.confirmed_error >= 0 ? json_num(k.confirmed_error) : "null")
       << ", \"confirm_scatter\": " << params_json(k.confirm_scatter)
       << ", \"gain_pct_surrogate\": " << json_num(k.gain_pct) << "}" << (c + 1 < d.candidates.size() ? "," : "") << "\n";
  }
  js << "  ]\n}\n";
  write_text_atomic((fs::path(dir) / "report.json").string(), js.str(), &outputs);

  const std::string fig = (fs::path(dir) / "heldout_errors").string();
  plot_errors(d, fig, &outputs);
  commit_outputs(outputs);
}

}  // namespace dd::calib
