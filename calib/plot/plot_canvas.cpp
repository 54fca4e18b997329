#include "calib/plot/plot_canvas.hpp"

#include <cairo-svg.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "calib/table/text_out.hpp"

namespace dd::calib::plot {

namespace {
constexpr const char* kFont = "DejaVu Sans";  ///< renders UTF-8 Greek with the toy text API
}

Rgb viridis(double t) {
  static const Rgb a[] = {{0.267, 0.005, 0.329}, {0.283, 0.141, 0.458}, {0.254, 0.265, 0.530},
                          {0.207, 0.372, 0.553}, {0.164, 0.471, 0.558}, {0.128, 0.567, 0.551},
                          {0.135, 0.659, 0.518}, {0.267, 0.749, 0.441}, {0.478, 0.821, 0.318},
                          {0.741, 0.873, 0.150}, {0.993, 0.906, 0.144}};
  constexpr int n = sizeof(a) / sizeof(a[0]);
  t = std::clamp(t, 0.0, 1.0) * (n - 1);
  const int i = std::min(int(t), n - 2);
  const double u = t - i;
  return {a[i].r + u * (a[i + 1].r - a[i].r), a[i].g + u * (a[i + 1].g - a[i].g), a[i].b + u * (a[i + 1].b - a[i].b)};
}

std::vector<double> nice_ticks(double lo, double hi, int n) {
  // Not finite, empty or too narrow to step through in doubles (a constant observable of 1e20): a range that is.
  if (!std::isfinite(lo) || !std::isfinite(hi)) lo = 0, hi = 1;
  if (!(hi - lo > 1e-9 * std::max(std::abs(lo), std::abs(hi)))) {
    const double pad = std::max(1e-12, 0.5 * std::abs(lo));
    lo -= pad, hi += pad;
  }
  const double raw = (hi - lo) / std::max(n, 1);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  std::vector<double> t;
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + 1e-9 * step && t.size() < 10000; v += step)
    t.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
  return t;
}

std::string tick_label(double v, double step) {
  int dec = std::max(0, -int(std::floor(std::log10(step) + 1e-9)));
  const double scaled = step * std::pow(10.0, dec);
  if (std::abs(scaled - std::round(scaled)) > 1e-6) ++dec;  // e.g. step 0.25 needs two decimals
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", std::min(dec, 6), v);
  return buf;
}

void set_font(cairo_t* cr, double size, bool bold) {
  cairo_select_font_face(cr, kFont, CAIRO_FONT_SLANT_NORMAL, bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
}

void text(cairo_t* cr, const std::string& s, double x, double y, double ax, double ay) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_move_to(cr, x - e.x_bearing - ax * e.width, y - e.y_bearing - (1 - ay) * e.height);
  cairo_show_text(cr, s.c_str());
}

namespace {

/// Draws "μ" + subscript at (x, y) (baseline left), returns the advance.
double mu_label(cairo_t* cr, const std::string& sub, double x, double y, double size) {
  set_font(cr, size);
  cairo_text_extents_t e, es;
  cairo_text_extents(cr, "μ", &e);
  cairo_move_to(cr, x, y);
  cairo_show_text(cr, "μ");
  set_font(cr, size * 0.7);
  cairo_text_extents(cr, sub.c_str(), &es);
  cairo_move_to(cr, x + e.x_advance + 0.5, y + size * 0.25);
  cairo_show_text(cr, sub.c_str());
  return e.x_advance + 0.5 + es.x_advance;
}

double mu_width(cairo_t* cr, const std::string& sub, double size) {
  cairo_text_extents_t e, es;
  set_font(cr, size);
  cairo_text_extents(cr, "μ", &e);
  set_font(cr, size * 0.7);
  cairo_text_extents(cr, sub.c_str(), &es);
  return e.x_advance + 0.5 + es.x_advance;
}

}  // namespace

void axes(cairo_t* cr, const Frame& f, const std::string& title) {
  const double x0 = f.left, x1 = f.left + f.plot_w(), y0 = f.top, y1 = f.top + f.plot_h();
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.2);
  cairo_rectangle(cr, x0, y0, f.plot_w(), f.plot_h());
  cairo_stroke(cr);
  set_font(cr, 13);
  cairo_set_line_width(cr, 1.0);
  const auto tx = nice_ticks(f.field.x0, f.field.x1, 6), ty = nice_ticks(f.field.y0, f.field.y1, 6);
  const double sx = tx.size() > 1 ? tx[1] - tx[0] : 1, sy = ty.size() > 1 ? ty[1] - ty[0] : 1;
  for (double v : tx) {
    const double p = f.px(v);
    cairo_move_to(cr, p, y1);
    cairo_line_to(cr, p, y1 - 6);
    cairo_move_to(cr, p, y0);
    cairo_line_to(cr, p, y0 + 6);
    cairo_stroke(cr);
    text(cr, tick_label(v, sx), p, y1 + 8, 0.5, 1.0);
  }
  for (double v : ty) {
    const double p = f.py(v);
    cairo_move_to(cr, x0, p);
    cairo_line_to(cr, x0 + 6, p);
    cairo_move_to(cr, x1, p);
    cairo_line_to(cr, x1 - 6, p);
    cairo_stroke(cr);
    text(cr, tick_label(v, sy), x0 - 8, p, 1.0, 0.5);
  }
  const double size = 17;
  mu_label(cr, "pp", 0.5 * (x0 + x1) - 0.5 * mu_width(cr, "pp", size), f.height - 14, size);
  cairo_save(cr);
  cairo_translate(cr, 24, 0.5 * (y0 + y1) + 0.5 * mu_width(cr, "r", size));
  cairo_rotate(cr, -M_PI / 2);
  mu_label(cr, "r", 0, 0, size);
  cairo_restore(cr);
  set_font(cr, 15, true);
  text(cr, title, 0.5 * (x0 + x1), 12, 0.5, 1.0);
}

void paint_cells(cairo_t* cr, const Frame& f, const Raster& r, const std::vector<Rgb>& c,
                 const std::vector<double>& alpha) {
  cairo_surface_t* img = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, r.nx, r.ny);
  cairo_surface_flush(img);
  unsigned char* data = cairo_image_surface_get_data(img);
  const int stride = cairo_image_surface_get_stride(img);
  for (int j = 0; j < r.ny; ++j) {
    auto* row = reinterpret_cast<uint32_t*>(data + size_t(r.ny - 1 - j) * stride);  // image rows grow downwards
    for (int i = 0; i < r.nx; ++i) {
      const size_t k = size_t(j) * r.nx + i;
      const double a = alpha[k];
      auto ch = [&](double v) { return uint32_t(std::lround(std::clamp(v * a, 0.0, 1.0) * 255)); };
      row[i] = uint32_t(std::lround(a * 255)) << 24 | ch(c[k].r) << 16 | ch(c[k].g) << 8 | ch(c[k].b);
    }
  }
  cairo_surface_mark_dirty(img);
  cairo_save(cr);
  cairo_rectangle(cr, f.left, f.top, f.plot_w(), f.plot_h());
  cairo_clip(cr);
  cairo_translate(cr, f.left, f.top);
  cairo_scale(cr, f.plot_w() / r.nx, f.plot_h() / r.ny);
  cairo_set_source_surface(cr, img, 0, 0);
  cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_NEAREST);
  cairo_paint(cr);
  cairo_restore(cr);
  cairo_surface_destroy(img);
}

void hatch(cairo_t* cr, const Frame& f, const Mask& m, int nx, int ny, Rgb c, double spacing, int sign) {
  cairo_surface_t* mask = cairo_image_surface_create(CAIRO_FORMAT_A8, nx, ny);
  cairo_surface_flush(mask);
  unsigned char* data = cairo_image_surface_get_data(mask);
  const int stride = cairo_image_surface_get_stride(mask);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) data[size_t(ny - 1 - j) * stride + i] = m[size_t(j) * nx + i] ? 255 : 0;
  cairo_surface_mark_dirty(mask);
  // Draw the hatch lines into a group, then show that group only through the mask.
  cairo_save(cr);
  cairo_rectangle(cr, f.left, f.top, f.plot_w(), f.plot_h());
  cairo_clip(cr);
  cairo_push_group(cr);
  cairo_set_source_rgb(cr, c.r, c.g, c.b);
  cairo_set_line_width(cr, 1.3);
  const double w = f.plot_w(), h = f.plot_h();
  for (double d = -h; d < w + h; d += spacing) {
    cairo_move_to(cr, f.left + d, sign > 0 ? f.top + h : f.top);
    cairo_line_to(cr, f.left + d + h, sign > 0 ? f.top : f.top + h);
  }
  cairo_stroke(cr);
  cairo_pattern_t* lines = cairo_pop_group(cr);
  cairo_set_source(cr, lines);
  cairo_pattern_t* mp = cairo_pattern_create_for_surface(mask);
  cairo_matrix_t mat;
  cairo_matrix_init_scale(&mat, nx / w, ny / h);
  cairo_matrix_translate(&mat, -f.left, -f.top);
  cairo_pattern_set_matrix(mp, &mat);
  cairo_pattern_set_filter(mp, CAIRO_FILTER_NEAREST);
  cairo_mask(cr, mp);
  cairo_pattern_destroy(mp);
  cairo_pattern_destroy(lines);
  cairo_restore(cr);
  cairo_surface_destroy(mask);
}

void stroke_segments(cairo_t* cr, const Frame& f, const std::vector<Segment>& s, Rgb c, double width, bool dashed) {
  cairo_save(cr);
  cairo_rectangle(cr, f.left, f.top, f.plot_w(), f.plot_h());
  cairo_clip(cr);
  cairo_set_source_rgb(cr, c.r, c.g, c.b);
  cairo_set_line_width(cr, width);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  if (dashed) {
    const double d[] = {6.0, 4.0};
    cairo_set_dash(cr, d, 2, 0);
  }
  for (const auto& g : s) {
    cairo_move_to(cr, f.px(g.x0), f.py(g.y0));
    cairo_line_to(cr, f.px(g.x1), f.py(g.y1));
  }
  cairo_stroke(cr);
  cairo_restore(cr);
}

void colour_bar(cairo_t* cr, const Frame& f, const std::vector<double>& levels, const std::string& label) {
  const double x = f.left + f.plot_w() + 22, w = 18, y0 = f.top, h = f.plot_h();
  const size_t n = levels.size() - 1;
  for (size_t k = 0; k < n; ++k) {
    const Rgb c = viridis((k + 0.5) / n);
    cairo_set_source_rgb(cr, c.r, c.g, c.b);
    cairo_rectangle(cr, x, y0 + h - (k + 1) * h / n, w, h / n + 0.5);
    cairo_fill(cr);
  }
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.0);
  cairo_rectangle(cr, x, y0, w, h);
  cairo_stroke(cr);
  set_font(cr, 12);
  const double step = levels[1] - levels[0];
  const size_t every = n > 10 ? 2 : 1;
  for (size_t k = 0; k <= n; k += every) {
    const double p = y0 + h - k * h / n;
    cairo_move_to(cr, x + w, p);
    cairo_line_to(cr, x + w + 4, p);
    cairo_stroke(cr);
    text(cr, tick_label(levels[k], step), x + w + 7, p, 0.0, 0.5);
  }
  cairo_save(cr);
  set_font(cr, 14);
  cairo_translate(cr, f.width - 14, y0 + 0.5 * h);
  cairo_rotate(cr, -M_PI / 2);
  text(cr, label, 0, 0, 0.5, 0.0);
  cairo_restore(cr);
}

void marker_star(cairo_t* cr, double x, double y, double r) {
  for (int k = 0; k < 10; ++k) {
    const double a = -M_PI / 2 + k * M_PI / 5, rr = (k % 2) ? 0.45 * r : r;
    if (k == 0) cairo_move_to(cr, x + rr * std::cos(a), y + rr * std::sin(a));
    else cairo_line_to(cr, x + rr * std::cos(a), y + rr * std::sin(a));
  }
  cairo_close_path(cr);
}

void legend(cairo_t* cr, const Frame& f, const std::vector<LegendEntry>& entries) {
  const double x = f.left + f.plot_w() + 14, row = 22;
  double y = f.top + 4;
  set_font(cr, 11.5);
  for (const auto& e : entries) {
    const double bx = x, by = y, bw = 18, bh = 12;
    cairo_set_line_width(cr, 1.2);
    if (e.kind == LegendEntry::marker) {
      marker_star(cr, bx + bw / 2, by + bh / 2, 7);
      cairo_set_source_rgb(cr, e.colour.r, e.colour.g, e.colour.b);
      cairo_fill_preserve(cr);
      cairo_set_source_rgb(cr, 0, 0, 0);
      cairo_stroke(cr);
    } else if (e.kind == LegendEntry::fill) {
      cairo_rectangle(cr, bx, by, bw, bh);
      cairo_set_source_rgba(cr, e.colour.r, e.colour.g, e.colour.b, 0.35);
      cairo_fill_preserve(cr);
      cairo_set_source_rgb(cr, e.colour.r, e.colour.g, e.colour.b);
      cairo_stroke(cr);
    } else {
      cairo_save(cr);
      cairo_rectangle(cr, bx, by, bw, bh);
      cairo_clip_preserve(cr);
      cairo_set_source_rgb(cr, e.colour.r, e.colour.g, e.colour.b);
      cairo_stroke(cr);
      const int s = e.kind == LegendEntry::hatch_fwd ? 1 : -1;
      for (double d = -bh; d < bw + bh; d += 5) {
        cairo_move_to(cr, bx + d, s > 0 ? by + bh : by);
        cairo_line_to(cr, bx + d + bh, s > 0 ? by : by + bh);
      }
      cairo_stroke(cr);
      cairo_restore(cr);
    }
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, e.label, bx + bw + 6, by + bh / 2, 0.0, 0.5);
    y += row;
  }
}

namespace {

cairo_status_t append_bytes(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

}  // namespace

void render(const std::string& base, const Frame& f, const std::function<void(cairo_t*)>& draw,
            dd::io::OutputSet* outputs) {
  std::string png_bytes, svg_bytes;
  cairo_surface_t* png = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, int(f.width), int(f.height));
  cairo_t* cr = cairo_create(png);
  draw(cr);
  cairo_destroy(cr);
  const auto st = cairo_surface_write_to_png_stream(png, append_bytes, &png_bytes);
  cairo_surface_destroy(png);
  if (st != CAIRO_STATUS_SUCCESS) throw RunError("cannot write " + base + ".png: " + cairo_status_to_string(st));
  cairo_surface_t* svg = cairo_svg_surface_create_for_stream(append_bytes, &svg_bytes, f.width, f.height);
  cr = cairo_create(svg);
  draw(cr);
  cairo_destroy(cr);
  cairo_surface_finish(svg);
  const auto st2 = cairo_surface_status(svg);
  cairo_surface_destroy(svg);
  if (st2 != CAIRO_STATUS_SUCCESS) throw RunError("cannot write " + base + ".svg: " + cairo_status_to_string(st2));
  dd::io::OutputSet local;
  dd::io::OutputSet& set = outputs ? *outputs : local;
  write_text_atomic(base + ".png", png_bytes, &set);
  write_text_atomic(base + ".svg", svg_bytes, &set);
  if (!outputs) commit_outputs(local);
}

}  // namespace dd::calib::plot
