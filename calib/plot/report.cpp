#include "calib/plot/report.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "calib/errors.hpp"
#include "calib/plot/plot.hpp"
#include "calib/table/text_out.hpp"

namespace dd::calib {

namespace {

std::string md_num(double v, int prec = 4) { return std::isfinite(v) ? json_num(v, prec) : "n/a"; }

std::string non_empty_ceds(const IsoResult& r) {
  std::string s;
  for (const auto& c : r.ceds)
    if (c.verdict != OverlapVerdict::empty) s += (s.empty() ? "" : ", ") + json_num(c.ced_j_m3);
  return s.empty() ? "none" : s;
}

}  // namespace

std::string report_markdown(const IsoResult& r) {
  std::ostringstream o;
  const char* conn = r.options.connectivity == Connectivity::four ? "4" : "8";
  o << "# Calibration overlap report\n\n"
    << "Measurements: `" << r.measurements.source << "`; field mu_pp in [" << r.field.x0 << ", " << r.field.x1
    << "], mu_r in [" << r.field.y0 << ", " << r.field.y1 << "]; raster " << r.options.nx << " x " << r.options.ny
    << ", " << conn << "-connectivity.\n\n"
    << "CED values with a non-empty overlap: **" << non_empty_ceds(r) << "**\n\n";
  for (const auto& c : r.ceds) {
    o << "## CED = " << json_num(c.ced_j_m3) << " J/m^3, AED = " << json_num(c.aed_j_m3) << " J/m^3\n\n"
      << "Runs: " << c.n_runs << " (ok " << c.n_ok << ", unstable " << c.n_unstable << ", failed " << c.n_failed
      << "; unstable and failed runs are masked from fitting)\n\n"
      << "Overlap: **" << to_string(c.verdict) << "**, " << c.parts << " part(s), area " << md_num(c.overlap_area)
      << " (mu_pp*mu_r), " << md_num(100 * c.overlap_fraction, 3) << " % of the field\n\n";
    if (c.best.found) {
      o << "Best point: mu_pp = " << md_num(c.best.friction_pp) << ", mu_r = " << md_num(c.best.rolling_friction)
        << ", RMS relative error " << md_num(100 * c.best.rms_rel_error, 3) << " %"
        << (c.best.in_overlap ? " (inside the overlap)" : " (outside the overlap)")
        << (c.best.restricted_to_flow_state ? "; searched where the arching/flow constraints hold" : "") << "\n\n"
        << "| observable@opening | simulated | measured | error |\n|---|---|---|---|\n";
      for (const auto& e : c.best.errors)
        o << "| " << e.name << " | " << md_num(e.sim) << " | " << md_num(e.meas) << " | "
          << md_num(100 * e.rel_error, 3) << " % |\n";
      o << "\n";
    }
    o << "| opening m | observable | target | band | surface | points | LOO RMS | LOO max | band area |\n"
      << "|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& rr : c.responses)
      o << "| " << rr.slot_width_m << " | " << key_of(rr.target.observable) << " | " << md_num(rr.target.mean)
        << (rr.target.use ? "" : " (not used)") << " | +-" << md_num(rr.target.half_width) << " | "
        << (rr.has_data ? rr.surface : "no data") << " | " << rr.n_points << " | " << md_num(rr.loo_rms) << " | "
        << md_num(rr.loo_max) << " | " << md_num(rr.band_area) << " |\n";
    o << "\n| opening m | experiment | constraint | region area |\n|---|---|---|---|\n";
    for (const auto& a : c.arching)
      o << "| " << a.slot_width_m << " | " << (a.arched_in_experiment ? "arched" : "flowed") << " | "
        << (!a.has_data ? "no data" : !a.constraint ? "none" : a.arched_in_experiment ? "P(arching) >= 0.5" : "P(arching) < 0.5")
        << " | " << md_num(a.region_area) << " |\n";
    o << "\n";
    if (!c.masked_ids.empty()) {
      o << "Masked runs:";
      for (const auto& id : c.masked_ids) o << " `" << id << "`";
      o << "\n\n";
    }
    for (const auto& w : c.warnings) o << "- warning: " << w << "\n";
    if (!c.warnings.empty()) o << "\n";
  }
  return o.str();
}

std::string report_json(const IsoResult& r) {
  std::ostringstream o;
  o << "{\n  \"measurements\": " << json_quote(r.measurements.source) << ",\n  \"field\": {\"friction_pp\": ["
    << json_num(r.field.x0) << ", " << json_num(r.field.x1) << "], \"rolling_friction\": [" << json_num(r.field.y0) << ", "
    << json_num(r.field.y1) << "]},\n  \"raster\": [" << r.options.nx << ", " << r.options.ny << "],\n  \"connectivity\": "
    << (r.options.connectivity == Connectivity::four ? 4 : 8) << ",\n  \"non_empty_ced_j_m3\": [";
  bool first = true;
  for (const auto& c : r.ceds)
    if (c.verdict != OverlapVerdict::empty) {
      o << (first ? "" : ", ") << json_num(c.ced_j_m3);
      first = false;
    }
  o << "],\n  \"ceds\": [";
  for (size_t i = 0; i < r.ceds.size(); ++i) {
    const auto& c = r.ceds[i];
    o << (i ? "," : "") << "\n    {\"ced_j_m3\": " << json_num(c.ced_j_m3) << ", \"aed_j_m3\": " << json_num(c.aed_j_m3)
      << ", \"runs\": " << c.n_runs << ", \"ok\": " << c.n_ok << ", \"unstable\": " << c.n_unstable
      << ", \"failed\": " << c.n_failed << ",\n     \"masked_ids\": [";
    for (size_t k = 0; k < c.masked_ids.size(); ++k) o << (k ? ", " : "") << json_quote(c.masked_ids[k]);
    o << "],\n     \"overlap\": {\"verdict\": " << json_quote(to_string(c.verdict)) << ", \"parts\": " << c.parts
      << ", \"area\": " << json_num(c.overlap_area) << ", \"fraction\": " << json_num(c.overlap_fraction) << "},\n"
      << "     \"best\": ";
    if (!c.best.found) {
      o << "null";
    } else {
      o << "{\"friction_pp\": " << json_num(c.best.friction_pp) << ", \"rolling_friction\": "
        << json_num(c.best.rolling_friction) << ", \"rms_rel_error\": " << json_num(c.best.rms_rel_error)
        << ", \"in_overlap\": " << (c.best.in_overlap ? "true" : "false") << ", \"errors\": [";
      for (size_t k = 0; k < c.best.errors.size(); ++k) {
        const auto& e = c.best.errors[k];
        o << (k ? ", " : "") << "{\"name\": " << json_quote(e.name) << ", \"sim\": " << json_num(e.sim)
          << ", \"meas\": " << json_num(e.meas) << ", \"rel_error\": " << json_num(e.rel_error) << "}";
      }
      o << "]}";
    }
    o << ",\n     \"responses\": [";
    for (size_t k = 0; k < c.responses.size(); ++k) {
      const auto& rr = c.responses[k];
      o << (k ? "," : "") << "\n       {\"slot_width_m\": " << json_num(rr.slot_width_m) << ", \"observable\": "
        << json_quote(key_of(rr.target.observable)) << ", \"mean\": " << json_num(rr.target.mean) << ", \"half_width\": "
        << json_num(rr.target.half_width) << ", \"used\": " << (rr.target.use ? "true" : "false")
        << ", \"has_data\": " << (rr.has_data ? "true" : "false") << ", \"surface\": " << json_quote(rr.surface)
        << ", \"points\": " << rr.n_points << ", \"nan_values\": " << rr.n_nan << ", \"loo_rms\": "
        << json_num(rr.loo_rms) << ", \"loo_max\": " << json_num(rr.loo_max) << ", \"band_area\": " << json_num(rr.band_area) << "}";
    }
    o << "],\n     \"arching\": [";
    for (size_t k = 0; k < c.arching.size(); ++k) {
      const auto& a = c.arching[k];
      o << (k ? ", " : "") << "{\"slot_width_m\": " << json_num(a.slot_width_m) << ", \"arched_in_experiment\": "
        << (a.arched_in_experiment ? "true" : "false") << ", \"constraint\": " << (a.constraint ? "true" : "false")
        << ", \"has_data\": " << (a.has_data ? "true" : "false") << ", \"region_area\": " << json_num(a.region_area) << "}";
    }
    o << "],\n     \"warnings\": [";
    for (size_t k = 0; k < c.warnings.size(); ++k) o << (k ? ", " : "") << json_quote(c.warnings[k]);
    o << "]}";
  }
  o << "\n  ]\n}\n";
  return o.str();
}

void write_report(const IsoResult& r, const std::string& dir, dd::io::OutputSet* outputs) {
  std::filesystem::create_directories(dir);
  dd::io::OutputSet local;  // report.md and report.json together
  for (const auto& [name, text] : {std::pair{"report.md", report_markdown(r)}, std::pair{"report.json", report_json(r)}}) {
    write_text_atomic((std::filesystem::path(dir) / name).string(), text, outputs ? outputs : &local);
  }
  if (!outputs) commit_outputs(local);
}

void write_report_and_plots(const IsoResult& r, const std::string& dir, bool plots) {
  dd::io::OutputSet outputs;
  write_report(r, dir, &outputs);
  if (plots) plot_all(r, dir, &outputs);
  commit_outputs(outputs);
}

}  // namespace dd::calib
