#include "calib/plot/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "calib/plot/plot_canvas.hpp"

namespace dd::calib {

using plot::Frame;
using plot::Rgb;

namespace {

/// Okabe-Ito colours, distinguishable with colour-vision deficiency.
const Rgb kBandColours[] = {{0.000, 0.447, 0.698}, {0.902, 0.624, 0.000}, {0.000, 0.620, 0.451},
                            {0.800, 0.475, 0.655}, {0.337, 0.706, 0.914}, {0.835, 0.369, 0.000},
                            {0.941, 0.894, 0.259}, {0.3, 0.3, 0.3}};
const Rgb kArching{0.80, 0.10, 0.10};
const Rgb kOverlap{0.10, 0.10, 0.10};

std::string ced_text(const CedResult& c) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "CED = %g kJ/m³", c.ced_j_m3 / 1e3);
  std::string s = buf;
  if (std::abs(c.aed_j_m3 - c.ced_j_m3) > 1e-6 * c.ced_j_m3) {
    std::snprintf(buf, sizeof buf, ", AED = %g kJ/m³", c.aed_j_m3 / 1e3);
    s += buf;
  }
  return s;
}

std::string mm(double slot_m) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g mm", slot_m * 1e3);
  return buf;
}

void white(cairo_t* cr) {
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
}

}  // namespace

std::string ced_stem(const CedResult& c) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "ced%.0f", c.ced_j_m3);
  std::string s = buf;
  if (std::abs(c.aed_j_m3 - c.ced_j_m3) > 1e-6 * c.ced_j_m3) {
    std::snprintf(buf, sizeof buf, "_aed%.0f", c.aed_j_m3);
    s += buf;
  }
  return s;
}

void plot_response(const ResponseResult& rr, const CedResult& c, const Field& field, const std::string& base,
                   dd::io::OutputSet* outputs) {
  Frame f;
  f.field = field;
  f.top = 72;
  const Raster& r = rr.raster;
  // The range of the finite cells (a surface that is constant, or not finite somewhere, still plots).
  double lo_v = std::numeric_limits<double>::infinity(), hi_v = -lo_v;
  for (double v : r.v)
    if (std::isfinite(v)) lo_v = std::min(lo_v, v), hi_v = std::max(hi_v, v);
  if (!(hi_v >= lo_v)) lo_v = 0, hi_v = 1;
  const double* lo = &lo_v;
  const double* hi = &hi_v;
  auto levels = plot::nice_ticks(*lo, *hi > *lo ? *hi : *lo + 1, 10);
  if (levels.empty()) levels = {*lo, *lo + 1};
  const double step = levels.size() > 1 ? levels[1] - levels[0] : 1;
  if (levels.front() > *lo) levels.insert(levels.begin(), levels.front() - step);
  if (levels.back() < *hi) levels.push_back(levels.back() + step);
  if (levels.size() < 2) levels.push_back(levels.back() + step);
  const size_t n = levels.size() - 1;
  std::vector<Rgb> colour(r.v.size());
  for (size_t k = 0; k < r.v.size(); ++k) {
    if (!std::isfinite(r.v[k])) {
      colour[k] = {0.6, 0.6, 0.6};
      continue;
    }
    const double idx = std::clamp(std::floor((r.v[k] - levels[0]) / step), 0.0, static_cast<double>(n - 1));
    colour[k] = plot::viridis((static_cast<size_t>(idx) + 0.5) / n);
  }
  const double lo_b = rr.target.mean - rr.target.half_width, hi_b = rr.target.mean + rr.target.half_width;
  char sub[160];
  std::snprintf(sub, sizeof sub, "hatched: %g ± %.3g (%s)%s", rr.target.mean, rr.target.half_width,
                label_of(rr.target.observable), rr.target.use ? "" : ", not a constraint");
  const std::string title = ced_text(c) + " — " + mm(rr.slot_width_m) + " opening";
  plot::render(base, f, [&](cairo_t* cr) {
    white(cr);
    plot::paint_cells(cr, f, r, colour, std::vector<double>(r.v.size(), 1.0));
    for (size_t k = 1; k < n; ++k) plot::stroke_segments(cr, f, iso_segments(r, levels[k]), {0.15, 0.15, 0.15}, 0.7);
    plot::hatch(cr, f, rr.band, r.nx, r.ny, {1, 1, 1}, 7, 1);
    plot::stroke_segments(cr, f, iso_segments(r, lo_b), {1, 1, 1}, 2.6);
    plot::stroke_segments(cr, f, iso_segments(r, hi_b), {1, 1, 1}, 2.6);
    plot::stroke_segments(cr, f, iso_segments(r, lo_b), {0, 0, 0}, 1.2);
    plot::stroke_segments(cr, f, iso_segments(r, hi_b), {0, 0, 0}, 1.2);
    plot::stroke_segments(cr, f, iso_segments(r, rr.target.mean), {0, 0, 0}, 1.2, true);
    plot::axes(cr, f, title);
    plot::set_font(cr, 12.5);
    plot::text(cr, sub, f.left + 0.5 * f.plot_w(), f.top - 10, 0.5, 0.0);
    plot::colour_bar(cr, f, levels, label_of(rr.target.observable));
  }, outputs);
}

void plot_overlap(const CedResult& c, const Field& field, const std::string& base, dd::io::OutputSet* outputs) {
  Frame f;
  f.field = field;
  f.right = 215;
  f.width = 745;
  std::vector<plot::LegendEntry> legend;
  const Raster* like = nullptr;
  for (const auto& rr : c.responses)
    if (rr.has_data) like = &rr.raster;
  for (const auto& a : c.arching)
    if (!like && a.has_data) like = &a.probability;
  plot::render(base, f, [&](cairo_t* cr) {
    white(cr);
    legend.clear();
    size_t k = 0;
    for (const auto& rr : c.responses) {
      if (!rr.has_data || !rr.target.use) continue;
      const Rgb col = kBandColours[k++ % (sizeof(kBandColours) / sizeof(kBandColours[0]))];
      std::vector<Rgb> cc(rr.band.size(), col);
      std::vector<double> alpha(rr.band.size());
      for (size_t q = 0; q < alpha.size(); ++q) alpha[q] = rr.band[q] ? 0.13 : 0.0;
      plot::paint_cells(cr, f, rr.raster, cc, alpha);
      plot::stroke_segments(cr, f, mask_outline(rr.band, rr.raster), col, 2.0);
      std::string name = rr.target.observable == Observable::mass_loss ? "mass loss"
                         : rr.target.observable == Observable::aor ? "AOR"
                         : rr.target.observable == Observable::flow_rate ? "flow rate" : "shear angle";
      legend.push_back({name + ", " + mm(rr.slot_width_m), col, plot::LegendEntry::fill});
    }
    for (const auto& a : c.arching) {
      if (!a.has_data || !a.arched_in_experiment) continue;
      plot::hatch(cr, f, a.region, a.probability.nx, a.probability.ny, kArching, 6, -1);
      plot::stroke_segments(cr, f, mask_outline(a.region, a.probability), kArching, 2.0, true);
      legend.push_back({"arching, " + mm(a.slot_width_m), kArching, plot::LegendEntry::hatch_back});
    }
    if (like) {
      std::vector<Rgb> cc(c.overlap.size(), kOverlap);
      std::vector<double> alpha(c.overlap.size());
      for (size_t q = 0; q < alpha.size(); ++q) alpha[q] = c.overlap[q] ? 0.55 : 0.0;
      plot::paint_cells(cr, f, *like, cc, alpha);
      plot::stroke_segments(cr, f, mask_outline(c.overlap, *like), {0, 0, 0}, 2.2);
    }
    char ov[96];
    std::snprintf(ov, sizeof ov, "overlap: %s (%d)", to_string(c.verdict), c.parts);
    legend.push_back({ov, kOverlap, plot::LegendEntry::fill});
    if (c.best.found) {
      plot::marker_star(cr, f.px(c.best.friction_pp), f.py(c.best.rolling_friction), 10);
      cairo_set_source_rgb(cr, 1.0, 0.85, 0.1);
      cairo_fill_preserve(cr);
      cairo_set_source_rgb(cr, 0, 0, 0);
      cairo_set_line_width(cr, 1.2);
      cairo_stroke(cr);
      char bp[96];
      std::snprintf(bp, sizeof bp, "best (%.2f, %.2f)", c.best.friction_pp, c.best.rolling_friction);
      legend.push_back({bp, {1.0, 0.85, 0.1}, plot::LegendEntry::marker});
    }
    plot::axes(cr, f, ced_text(c) + " — overlap of all bands");
    plot::legend(cr, f, legend);
  }, outputs);
}

std::vector<std::string> plot_all(const IsoResult& r, const std::string& dir, dd::io::OutputSet* outputs) {
  std::filesystem::create_directories(dir);
  std::vector<std::string> out;
  for (const auto& c : r.ceds) {
    const std::string stem = (std::filesystem::path(dir) / ced_stem(c)).string();
    for (const auto& rr : c.responses) {
      if (!rr.has_data) continue;
      char buf[64];
      std::snprintf(buf, sizeof buf, "_%s_w%.0fmm", key_of(rr.target.observable), rr.slot_width_m * 1e3);
      plot_response(rr, c, r.field, stem + buf, outputs);
      out.push_back(stem + buf);
    }
    plot_overlap(c, r.field, stem + "_overlap", outputs);
    out.push_back(stem + "_overlap");
  }
  return out;
}

}  // namespace dd::calib
