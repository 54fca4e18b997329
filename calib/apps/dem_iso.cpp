// dem-iso: iso-band calibration analysis of a results table against a measurement file (docs/calibration.md).
#include <CLI/CLI.hpp>
#include <cstdio>

#include "calib/errors.hpp"
#include "calib/plot/plot.hpp"
#include "calib/plot/report.hpp"
#include "calib/surface/iso.hpp"
#include "calib/table/measurements.hpp"
#include "calib/table/results_table.hpp"

namespace {

struct Options {
  std::string results, measurements, out = "iso";
  std::optional<double> band;
  int raster = 200, connectivity = 4;
  std::string surface = "auto";
  double smoothing = 0;
  std::vector<double> field;
  bool no_flow_constraint = false, no_plots = false;
};

/// The one verb: surfaces, bands and their overlap; report and figures into --out.
int cmd_analyse(const Options& o) {
  using namespace dd::calib;
  const auto runs = read_results_csv(o.results);
  const auto m = read_measurements(o.measurements, o.band);
  IsoOptions io;
  io.nx = io.ny = o.raster;
  io.kind = parse_surface_kind(o.surface);
  io.smoothing = o.smoothing;
  if (o.connectivity != 4 && o.connectivity != 8) throw InputError("", "--connectivity must be 4 or 8");
  io.connectivity = o.connectivity == 4 ? Connectivity::four : Connectivity::eight;
  io.flow_constraint = !o.no_flow_constraint;
  if (!o.field.empty()) {
    if (o.field.size() != 4 || !(o.field[1] > o.field[0]) || !(o.field[3] > o.field[2]))
      throw InputError("", "--field needs mu_pp_min,mu_pp_max,mu_r_min,mu_r_max with max > min");
    io.field = Field{o.field[0], o.field[1], o.field[2], o.field[3]};
  }
  const IsoResult r = analyse(runs, m, io);
  write_report_and_plots(r, o.out, !o.no_plots);
  for (const auto& c : r.ceds)
    std::printf("CED %g J/m3: overlap %s (%d parts, %.3g %% of field), best mu_pp=%.3f mu_r=%.3f rms=%.3g %%, "
                "masked %zu/%zu\n",
                c.ced_j_m3, to_string(c.verdict), c.parts, 100 * c.overlap_fraction, c.best.friction_pp,
                c.best.rolling_friction, 100 * c.best.rms_rel_error, c.n_unstable + c.n_failed, c.n_runs);
  std::printf("report: %s/report.md, %s/report.json\n", o.out.c_str(), o.out.c_str());
  return dd::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dem-iso: response surfaces, +-tolerance bands and their overlap over mu_pp x mu_r per CED"};
  Options o;
  app.add_option("results", o.results, "results table (CSV, from dem-sweep collect)")->required();
  app.add_option("measurements", o.measurements, "measurement file (TOML)")->required();
  app.add_option("--out,-o", o.out, "output folder for report.md, report.json and the figures");
  app.add_option("--band", o.band, "band half-width as a fraction of the mean (overrides [band].rel_tol)");
  app.add_option("--raster", o.raster, "raster cells per axis for areas and parts")->check(CLI::Range(10, 2000));
  app.add_option("--surface", o.surface, "auto|bilinear|rbf");
  app.add_option("--smoothing", o.smoothing, "RBF ridge term (0 = interpolate)");
  app.add_option("--connectivity", o.connectivity, "4 or 8 (connected parts of the overlap)");
  app.add_option("--field", o.field, "mu_pp_min,mu_pp_max,mu_r_min,mu_r_max (default: bounding box of the runs)")
      ->delimiter(',');
  app.add_flag("--no-flow-constraint", o.no_flow_constraint, "do not require flow at openings that flowed");
  app.add_flag("--no-plots", o.no_plots, "report only");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? dd::kExitOk : dd::kExitConfigError;
  }
  try {
    return cmd_analyse(o);
  } catch (const std::exception& e) {
    return dd::report_error("dem-iso", e);  // docs/errors.md
  }
}
