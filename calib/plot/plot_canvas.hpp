#pragma once
/// Drawing helpers for the dem-iso figures on a cairo context: the plot frame over the (mu_pp, mu_r) field,
/// ticks, Greek axis labels, raster images, hatching, line segments, a colour bar and a legend.
#include <cairo.h>

#include <functional>
#include <string>
#include <vector>

#include "calib/errors.hpp"
#include "calib/surface/contour.hpp"
#include "calib/surface/raster.hpp"

namespace dd::io {
class OutputSet;
}

namespace dd::calib::plot {

struct Rgb {
  double r, g, b;
};

/// Perceptually uniform map (viridis, 9 anchor colours, linear in between), t in [0, 1].
Rgb viridis(double t);

/// Figure size and the plot rectangle within it, pixels (1 px = 1 pt in SVG/PDF).
struct Frame {
  double width = 680, height = 540;
  double left = 78, right = 150, top = 52, bottom = 64;  ///< margins
  Field field;
  double px(double x) const { return left + (x - field.x0) / (field.x1 - field.x0) * plot_w(); }
  double py(double y) const { return height - bottom - (y - field.y0) / (field.y1 - field.y0) * plot_h(); }
  double plot_w() const { return width - left - right; }
  double plot_h() const { return height - top - bottom; }
};

/// "Nice" tick values (1, 2, 2.5, 5 x 10^k) covering [lo, hi] with about `n` steps.
std::vector<double> nice_ticks(double lo, double hi, int n);
std::string tick_label(double v, double step);

void set_font(cairo_t* cr, double size, bool bold = false);
/// Text anchored at (x, y); ax, ay in [0, 1] = left/bottom ... right/top of the text's extents.
void text(cairo_t* cr, const std::string& s, double x, double y, double ax, double ay);
/// Axes with ticks, tick labels, the labels "μ_pp" and "μ_r" (subscripts drawn smaller) and a title.
void axes(cairo_t* cr, const Frame& f, const std::string& title);
/// Paints one colour per raster cell (nearest-neighbour scaling) into the plot rectangle.
void paint_cells(cairo_t* cr, const Frame& f, const Raster& r, const std::vector<Rgb>& cell_colour,
                 const std::vector<double>& alpha);
/// Hatches the cells of `m` with diagonal lines of the given colour; `angle_sign` +1 or -1 for / or \.
void hatch(cairo_t* cr, const Frame& f, const Mask& m, int nx, int ny, Rgb c, double spacing_px, int angle_sign);
void stroke_segments(cairo_t* cr, const Frame& f, const std::vector<Segment>& s, Rgb c, double width,
                     bool dashed = false);
/// Vertical colour bar right of the plot with discrete `levels` (ascending) and a label.
void colour_bar(cairo_t* cr, const Frame& f, const std::vector<double>& levels, const std::string& label);

struct LegendEntry {
  std::string label;
  Rgb colour;
  enum Kind { fill, hatch_fwd, hatch_back, marker } kind = fill;
};
void legend(cairo_t* cr, const Frame& f, const std::vector<LegendEntry>& entries);
void marker_star(cairo_t* cr, double x, double y, double r);

/// Renders `draw` to base.png and base.svg, both written whole or neither (each encoded in memory, then written
/// by the checked writer of solver/io/safe_file.hpp). With `outputs`, both are only staged there and appear when
/// the caller commits the set (a command's outputs together). Throws dd::IoError naming the file (RunError if cairo cannot encode).
void render(const std::string& base, const Frame& f, const std::function<void(cairo_t*)>& draw,
            dd::io::OutputSet* outputs = nullptr);

}  // namespace dd::calib::plot
