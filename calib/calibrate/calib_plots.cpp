// Figures of the calibration report (cairo, off-screen; PNG + SVG, each written to a .part name and renamed).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "calib/calibrate/calib_report.hpp"
#include "calib/calibrate/calibration.hpp"
#include "calib/plot/plot.hpp"
#include "calib/plot/plot_canvas.hpp"
#include "calib/surface/iso.hpp"
#include "calib/surface/raster.hpp"

namespace dd::calib {

namespace fs = std::filesystem;
using plot::Rgb;

namespace {

template <class Draw>
void render_atomic(const std::string& base, double w, double h, Draw draw) {
  plot::Frame f;
  f.width = w;
  f.height = h;
  plot::render(base + ".part", f, draw);
  for (const char* ext : {".png", ".svg"}) fs::rename(base + ".part" + ext, base + ext);
}

void fill_rect(cairo_t* cr, double x, double y, double w, double h, Rgb c) {
  cairo_set_source_rgb(cr, c.r, c.g, c.b);
  cairo_rectangle(cr, x, y, w, h);
  cairo_fill(cr);
}

void frame_rect(cairo_t* cr, double x, double y, double w, double h) {
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.0);
  cairo_rectangle(cr, x, y, w, h);
  cairo_stroke(cr);
}

void dot(cairo_t* cr, double x, double y, double r, Rgb c) {
  cairo_set_source_rgb(cr, c.r, c.g, c.b);
  cairo_arc(cr, x, y, r, 0, 2 * M_PI);
  cairo_fill(cr);
}

/// Per-cell statistics of a 2-D projection of the uniform batch: points behind the cell, of them not ruled out,
/// and the least implausibility.
struct Projection {
  int bins = 24;
  std::vector<int> total, kept;
  std::vector<double> min_i;
};

Projection project(const Eigen::MatrixXd& U, const Eigen::VectorXd& I, int a, int b, double cutoff) {
  Projection p;
  const int n = p.bins * p.bins;
  p.total.assign(n, 0);
  p.kept.assign(n, 0);
  p.min_i.assign(n, INFINITY);
  for (int q = 0; q < int(U.rows()); ++q) {
    const int i = std::min(p.bins - 1, int(U(q, a) * p.bins)), j = std::min(p.bins - 1, int(U(q, b) * p.bins));
    const int k = j * p.bins + i;
    ++p.total[k];
    p.kept[k] += I[q] <= cutoff;
    p.min_i[k] = std::min(p.min_i[k], I[q]);
  }
  return p;
}

struct Panel {
  double x, y, size;
};

/// Lower panels: density of the NROY sample projected on the pair (the uniform batch is too thin once NROY is a
/// few per cent of the field); upper panels: least implausibility of the uniform batch, grey above the cut-off.
void draw_projection(cairo_t* cr, const Panel& pn, const Projection& p, bool depth, double cutoff) {
  const double cell = pn.size / p.bins;
  const int max_kept = std::max(1, *std::max_element(p.kept.begin(), p.kept.end()));
  for (int j = 0; j < p.bins; ++j)
    for (int i = 0; i < p.bins; ++i) {
      const int k = j * p.bins + i;
      Rgb c{0.93, 0.93, 0.93};
      if (depth && p.kept[k]) c = plot::viridis(0.15 + 0.85 * double(p.kept[k]) / max_kept);
      if (!depth && std::isfinite(p.min_i[k]) && p.min_i[k] <= cutoff) c = plot::viridis(1 - p.min_i[k] / cutoff);
      fill_rect(cr, pn.x + i * cell, pn.y + pn.size - (j + 1) * cell, cell + 0.3, cell + 0.3, c);
    }
}

void draw_runs(cairo_t* cr, const Panel& pn, const std::vector<RunPoint>& runs, int wave, int a, int b) {
  for (const auto& r : runs) {
    if (r.wave > wave) continue;
    const bool bad = r.record.status != RunStatus::ok;
    const Rgb c = bad ? Rgb{0.85, 0.1, 0.1} : r.wave == wave ? Rgb{0, 0, 0} : Rgb{0.55, 0.55, 0.55};
    dot(cr, pn.x + r.u[a] * pn.size, pn.y + (1 - r.u[b]) * pn.size, bad || r.wave == wave ? 2.2 : 1.6, c);
  }
}

void draw_diagonal(cairo_t* cr, const Panel& pn, const CalParameter& p, const Eigen::MatrixXd& nroy, int j) {
  const int bins = 20;
  std::vector<int> h(bins, 0);
  for (int q = 0; q < int(nroy.rows()); ++q) ++h[std::min(bins - 1, int(nroy(q, j) * bins))];
  const int hmax = std::max(1, *std::max_element(h.begin(), h.end()));
  for (int i = 0; i < bins; ++i) {
    const double bh = 0.6 * pn.size * h[i] / hmax;
    fill_rect(cr, pn.x + i * pn.size / bins, pn.y + pn.size - bh, pn.size / bins, bh, {0.55, 0.70, 0.85});
  }
  cairo_set_source_rgb(cr, 0, 0, 0);
  plot::set_font(cr, 11, true);
  plot::text(cr, p.name(), pn.x + pn.size / 2, pn.y + 8, 0.5, 1.0);
  plot::set_font(cr, 9.5);
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.3g ... %.3g%s", p.lo, p.hi, p.log ? " (log)" : "");
  plot::text(cr, buf, pn.x + pn.size / 2, pn.y + 24, 0.5, 1.0);
}

void plot_pairs(const CalibrationState& s, int k, const std::string& base) {
  const CalibrationConfig& c = s.folder.config;
  const std::vector<EmulatorSet> upto(s.sets.begin(), s.sets.begin() + k);
  const Eigen::VectorXd I = nroy_implausibility(upto, s.uniform, c);
  const Eigen::MatrixXd& nroy = s.waves[k - 1].nroy.points;
  const int d = c.dim();
  const double size = d <= 3 ? 190 : 150, gap = 8, margin = 20, top = 40;
  const double w = 2 * margin + d * size + (d - 1) * gap, h = top + margin + d * size + (d - 1) * gap;
  render_atomic(base, w, h, [&](cairo_t* cr) {
    fill_rect(cr, 0, 0, w, h, {1, 1, 1});
    for (int row = 0; row < d; ++row)
      for (int col = 0; col < d; ++col) {
        const Panel pn{margin + col * (size + gap), top + row * (size + gap), size};
        if (row == col) draw_diagonal(cr, pn, c.params[row], nroy, row);
        else if (row > col)
          draw_projection(cr, pn, project(nroy, Eigen::VectorXd::Zero(nroy.rows()), col, row, 1), true, 1);
        else draw_projection(cr, pn, project(s.uniform, I, col, row, c.cutoff), false, c.cutoff);
        if (row != col) draw_runs(cr, pn, s.runs, k, col, row);
        frame_rect(cr, pn.x, pn.y, pn.size, pn.size);
      }
    cairo_set_source_rgb(cr, 0, 0, 0);
    plot::set_font(cr, 14, true);
    char title[160];
    std::snprintf(title, sizeof title, "NROY after wave %d: %.3g %% of the field (x: column parameter, y: row)", k,
                  100 * s.waves[k - 1].nroy.fraction());
    plot::text(cr, title, w / 2, 12, 0.5, 1.0);
  });
}

}  // namespace

std::vector<std::string> plot_nroy_projections(const CalibrationState& s, const std::string& dir) {
  std::vector<std::string> out;
  if (s.folder.config.dim() < 2) return out;
  for (size_t k = 1; k <= s.sets.size(); ++k) {
    const std::string stem = "nroy_wave" + std::to_string(k);
    plot_pairs(s, int(k), (fs::path(dir) / stem).string());
    out.push_back(stem);
  }
  return out;
}

namespace {

void draw_loo_panel(cairo_t* cr, const Panel& pn, const Emulator& e) {
  double lo = INFINITY, hi = -INFINITY;
  for (size_t i = 0; i < e.y.size(); ++i) {
    const double sd = std::sqrt(e.loo.var[i]);
    lo = std::min({lo, e.y[i], e.loo.mean[i] - 2 * sd});
    hi = std::max({hi, e.y[i], e.loo.mean[i] + 2 * sd});
  }
  if (!(hi > lo)) hi = lo + 1;
  const double pad = 0.05 * (hi - lo);
  lo -= pad;
  hi += pad;
  auto px = [&](double v) { return pn.x + (v - lo) / (hi - lo) * pn.size; };
  auto py = [&](double v) { return pn.y + pn.size - (v - lo) / (hi - lo) * pn.size; };
  fill_rect(cr, pn.x, pn.y, pn.size, pn.size, {1, 1, 1});
  cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
  cairo_move_to(cr, px(lo), py(lo));
  cairo_line_to(cr, px(hi), py(hi));
  cairo_stroke(cr);
  for (size_t i = 0; i < e.y.size(); ++i) {
    const double sd = std::sqrt(e.loo.var[i]);
    const bool out = std::abs(e.loo.z[i]) > 2;
    cairo_set_source_rgb(cr, out ? 0.85 : 0.2, out ? 0.1 : 0.3, out ? 0.1 : 0.6);
    cairo_set_line_width(cr, 0.8);
    cairo_move_to(cr, px(e.y[i]), py(e.loo.mean[i] - 2 * sd));
    cairo_line_to(cr, px(e.y[i]), py(e.loo.mean[i] + 2 * sd));
    cairo_stroke(cr);
    dot(cr, px(e.y[i]), py(e.loo.mean[i]), 2.0, {out ? 0.85 : 0.1, out ? 0.1 : 0.2, out ? 0.1 : 0.5});
  }
  frame_rect(cr, pn.x, pn.y, pn.size, pn.size);
  cairo_set_source_rgb(cr, 0, 0, 0);
  plot::set_font(cr, 10);
  const auto ticks = plot::nice_ticks(lo, hi, 4);
  const double step = ticks.size() > 1 ? ticks[1] - ticks[0] : 1;
  for (double t : ticks) {
    plot::text(cr, plot::tick_label(t, step), px(t), pn.y + pn.size + 3, 0.5, 1.0);
    plot::text(cr, plot::tick_label(t, step), pn.x - 3, py(t), 1.0, 0.5);
  }
  char title[128];
  std::snprintf(title, sizeof title, "%s: n %d, |z|<=2 %.0f %%", e.target.name().c_str(), e.n_train,
                100 * e.loo_cover2);
  plot::set_font(cr, 11, true);
  plot::text(cr, title, pn.x + pn.size / 2, pn.y - 4, 0.5, 0.0);
}

}  // namespace

std::vector<std::string> plot_emulator_diagnostics(const CalibrationState& s, const std::string& dir) {
  const EmulatorSet& last = s.sets.back();
  const int n = int(last.ems.size()), cols = std::max(1, int(std::ceil(std::sqrt(double(n)))));
  const int rows = (n + cols - 1) / cols;
  const double size = 200, gx = 70, gy = 60, top = 50;
  const double w = gx + cols * (size + gx), h = top + rows * (size + gy);
  render_atomic((fs::path(dir) / "emulators").string(), w, h, [&](cairo_t* cr) {
    fill_rect(cr, 0, 0, w, h, {1, 1, 1});
    for (int k = 0; k < n; ++k)
      draw_loo_panel(cr, {gx + (k % cols) * (size + gx), top + 10 + (k / cols) * (size + gy), size}, last.ems[k]);
    cairo_set_source_rgb(cr, 0, 0, 0);
    plot::set_font(cr, 14, true);
    plot::text(cr, "Leave-one-out: predicted (+-2 sd, y) against simulated (x); red: |z| > 2", w / 2, 10, 0.5, 1.0);
  });
  return {"emulators"};
}

namespace {

int param_index(const CalibrationConfig& c, const std::string& name) {
  for (int j = 0; j < c.dim(); ++j)
    if (c.params[j].name() == name) return j;
  return -1;
}

double value_at(const CalibrationConfig& c, const std::vector<double>& u, const std::string& name) {
  for (const auto& [k, v] : point_assignment(c, u))
    if (k.size() >= name.size() && k.compare(k.size() - name.size(), name.size(), name) == 0) return std::stod(v);
  for (const auto& [k, v] : c.fixed)
    if (k.size() >= name.size() && k.compare(k.size() - name.size(), name.size(), name) == 0) return std::stod(v);
  return name == "aed_j_m3" ? value_at(c, u, "ced_j_m3") : 0.0;  // the solver's default: AED = CED
}

/// The emulators' means on a (mu_pp, mu_r) raster at one slice, as dem-iso's result of one CED.
CedResult slice_result(const CalibrationState& s, std::vector<double> u, int ipp, int ir, const Field& field) {
  const CalibrationConfig& c = s.folder.config;
  const int nx = c.raster, ny = c.raster;
  Eigen::MatrixXd U(nx * ny, c.dim());
  Raster grid = rasterize(field, nx, ny, [](double, double) { return 0.0; });
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      u[ipp] = c.params[ipp].unit(grid.x(i));
      u[ir] = c.params[ir].unit(grid.y(j));
      for (int q = 0; q < c.dim(); ++q) U(j * nx + i, q) = u[q];
    }
  CedResult r;
  r.ced_j_m3 = value_at(c, u, "ced_j_m3");
  r.aed_j_m3 = value_at(c, u, "aed_j_m3");
  r.overlap = all_mask(grid);
  for (const auto& e : s.sets.back().ems) {
    Eigen::VectorXd mean, var;
    e.gp.predict_many(U, mean, var);
    Raster ras = grid;
    ras.v.assign(mean.data(), mean.data() + mean.size());
    if (e.target.arching) {
      ArchingResult a;
      a.slot_width_m = e.target.slot_width_m;
      a.constraint = a.has_data = true;
      a.arched_in_experiment = e.target.z > 0.5;
      a.probability = ras;
      a.region = threshold_mask(ras, 0.5, a.arched_in_experiment);
      r.overlap = mask_and(r.overlap, a.region);
      r.arching.push_back(a);
      continue;
    }
    ResponseResult rr;
    rr.slot_width_m = e.target.slot_width_m;
    rr.target.observable = e.target.observable;
    rr.target.mean = e.target.z;
    rr.target.half_width = e.target.half_width;
    rr.has_data = true;
    rr.raster = ras;
    rr.band = band_mask(ras, e.target.z, e.target.half_width);
    r.overlap = mask_and(r.overlap, rr.band);
    r.responses.push_back(rr);
  }
  r.parts = label_components(r.overlap, nx, ny, Connectivity::four);
  r.verdict = r.parts == 0 ? OverlapVerdict::empty : r.parts == 1 ? OverlapVerdict::unique : OverlapVerdict::ambiguous;
  return r;
}

}  // namespace

std::vector<double> ced_slices(const CalibrationState& s) {
  const CalibrationConfig& c = s.folder.config;
  if (!c.ced_slices.empty()) return c.ced_slices;
  const int ic = param_index(c, "ced_j_m3");
  if (ic < 0) return {value_at(c, s.post.best_u, "ced_j_m3")};
  const CalParameter& p = c.params[ic];
  if (s.post.mean_u.empty()) return {p.value(s.post.best_u[ic])};
  return {p.value(s.post.q_lo_u[ic]), p.value(s.post.best_u[ic]), p.value(s.post.q_hi_u[ic])};
}

std::vector<std::string> plot_band_overlaps(const CalibrationState& s, const std::string& dir, std::string& why_not) {
  const CalibrationConfig& c = s.folder.config;
  const int ipp = param_index(c, "friction_pp"), ir = param_index(c, "rolling_friction"),
            ic = param_index(c, "ced_j_m3");
  if (ipp < 0 || ir < 0) {
    why_not = "No overlap figures: they need parameters ending in friction_pp and rolling_friction.";
    return {};
  }
  const Field field{c.params[ipp].lo, c.params[ipp].hi, c.params[ir].lo, c.params[ir].hi};
  std::vector<std::string> out;
  for (double ced : ced_slices(s)) {
    std::vector<double> u = s.post.best_u;
    if (ic >= 0) u[ic] = std::clamp(c.params[ic].unit(ced), 0.0, 1.0);
    CedResult r = slice_result(s, u, ipp, ir, field);
    r.best.found = true;
    r.best.friction_pp = c.params[ipp].value(s.post.best_u[ipp]);
    r.best.rolling_friction = c.params[ir].value(s.post.best_u[ir]);
    const std::string stem = "overlap_" + ced_stem(r);
    const std::string base = (fs::path(dir) / stem).string();
    plot_overlap(r, field, base + ".part");
    for (const char* ext : {".png", ".svg"}) fs::rename(base + ".part" + ext, base + ext);
    out.push_back(stem);
  }
  return out;
}

}  // namespace dd::calib
