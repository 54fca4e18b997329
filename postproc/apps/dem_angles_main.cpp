// dem-angles: thin CLI over dd_postproc. Parses flags into options, calls the library, maps errors to exit codes
// (docs/errors.md: 2 bad input or configuration, 4 I/O error, 1 anything else).
#include <CLI/CLI.hpp>

#include <filesystem>
#include <iostream>
#include <sstream>

#include "postproc/batch/measure.hpp"
#include "postproc/batch/table.hpp"
#include "postproc/errors.hpp"
#include "postproc/image/annotate.hpp"
#include "postproc/image/image_io.hpp"
#include "postproc/image/render_snapshot.hpp"
#include "postproc/image/synthetic_photo.hpp"
#include "postproc/io/atomic_write.hpp"
#include "postproc/io/case_geometry.hpp"
#include "postproc/io/liggghts_dump.hpp"
#include "postproc/io/run_file.hpp"
#include "postproc/particles/particle_profiles.hpp"
#include "postproc/particles/synthetic_heap.hpp"
#include "solver/core/errors.hpp"
#include "solver/geometry/frame.hpp"
#include "solver/io/safe_file.hpp"

namespace pp = dd::postproc;
namespace fs = std::filesystem;

namespace {

std::pair<double, double> parse_pair(const std::string& s, const std::string& what) {
  std::stringstream ss(s);
  std::string a, b;
  std::getline(ss, a, ',');
  std::getline(ss, b, ',');
  try {
    const double x = std::stod(a);
    return {x, b.empty() ? x : std::stod(b)};
  } catch (const std::exception&) {
    throw pp::InputError(what, "expected NUMBER or NUMBER,NUMBER, got '" + s + "'");
  }
}

/// --frame-offset DX,DY,DZ: three finite numbers (metres), else InputError naming the option.
Eigen::Vector3d parse_frame_offset(const std::string& s) {
  std::string problem;
  const auto v = dd::parse_frame_offset(s, &problem);
  if (!v) throw pp::InputError("--frame-offset", problem);
  return *v;
}

pp::Particles load_particles(const std::string& path, const std::string& snapshot, dd::ApparatusGeometry* geo,
                             const Eigen::Vector3d& frame_offset_m) {
  if (pp::looks_like_hdf5(path)) {
    pp::RunSnapshot s = pp::read_run_file(path, snapshot);
    if (geo) *geo = s.geometry;
    return s.particles;
  }
  if (!fs::exists(path)) throw pp::IoError(path, "no such file");
  pp::Particles p = pp::read_liggghts_dump(path, snapshot.empty() ? -1 : std::stol(snapshot)).particles;
  pp::apply_frame_offset(p, frame_offset_m);
  return p;
}

/// Refuses an output that names one of the inputs (it would be destroyed): InputError naming both.
void refuse_clash(const std::string& out, const std::vector<std::string>& inputs, const std::string& what) {
  if (out.empty()) return;
  const std::string in = dd::io::output_clashes(out, inputs);
  if (!in.empty()) throw pp::InputError(out, what + " is also an input (" + in + "); choose another output path");
}

/// Stages an output of this command: written (checked) to its temporary now, published by commit().
void stage(dd::io::OutputSet& outputs, const std::string& path, const std::string& bytes) {
  outputs.add(path, bytes, pp::temp_path_for(path));
}

struct Common {
  std::string case_path, calib_path, snapshot, fit_range = "0.2,0.8", frame_offset, depth_region = "all";
  double opening_mm = 0;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dem-angles: shear angle and angle of repose of the draw-down test from particle snapshots "
               "(HDF5 run files, LIGGGHTS dumps) and photos; drum and ROI surface angles for other rigs"};
  app.fallthrough();  // --case, --calib, --opening-mm ... also after a subcommand
  std::vector<std::string> inputs;
  pp::MeasureOptions mo;
  Common co;
  std::string out_dir, csv, json, annotate, mode = "drawdown";
  bool keep_going = false;
  app.add_option("inputs", inputs, "run files (.h5), LIGGGHTS dumps, photos (.png .jpg .bmp) or folders of them");
  app.add_option("--case", co.case_path, "case file (TOML) whose [apparatus] table gives the geometry");
  app.add_option("--calib", co.calib_path, "photo calibration file (TOML, docs/angles.md)");
  app.add_option("--frame-offset", co.frame_offset, "LIGGGHTS dumps in their own frame: DX,DY,DZ (m), the position "
                 "in the dump's frame of our origin (slot centre, mid-depth, top of the upper floor); default 0,0,0");
  app.add_option("--snapshot", co.snapshot, "run file: snapshot name or label (default /snapshots@final); dump: timestep");
  app.add_option("--fit-range", co.fit_range, "fitted part of the heap/crater height, fractions LO,HI")->capture_default_str();
  app.add_option("--depth-region", co.depth_region,
                 "particles: all | front (the layer at the Perspex, as the camera sees it) | bulk (away from both "
                 "walls) | front_bed (the bed behind a layer held on the Perspex)")->capture_default_str();
  app.add_option("--front-depth", mo.bands.front_depth_diameters,
                 "front region: depth from the front wall, particle diameters")->capture_default_str();
  app.add_option("--wall-gap", mo.bands.wall_gap_diameters,
                 "bulk region: distance kept from the front and back walls (bulk, front_bed: and the side walls), "
                 "particle diameters")->capture_default_str();
  app.add_option("--front-skip", mo.bands.front_skip_diameters,
                 "front_bed region: depth at the front wall left out, particle diameters")->capture_default_str();
  app.add_option("--front-bed-depth", mo.bands.front_bed_depth_diameters,
                 "front_bed region: depth read behind the skipped layer, particle diameters")->capture_default_str();
  app.add_option("--opening-mm", co.opening_mm, "slot width in mm (photos; default from the file name '<N>mm', "
                 "the calibration's [apparatus] or the case)");
  app.add_option("--mode", mode, "drawdown | drum | roi")->capture_default_str()->check(CLI::IsMember({"drawdown", "drum", "roi"}));
  app.add_option("--roi", mo.roi, "roi mode: circle:CX,CY,R or poly:X1,Y1,X2,Y2,X3,Y3,... (pixels)");
  app.add_option("--out-dir", out_dir, "write annotated PNGs and angles.csv/angles.json here");
  app.add_option("--csv", csv, "table CSV (a row per file and side); FILE_by_opening.csv gets the aggregate");
  app.add_option("--json", json, "table and aggregate as JSON");
  app.add_option("--annotate", annotate, "annotated PNG (single input)");
  app.add_flag("--keep-going", keep_going, "skip inputs that fail (reported on stderr) instead of stopping");

  auto* synth = app.add_subcommand("synth-photo", "render a synthetic draw-down photo with known angles");
  std::string s_shear = "78.57", s_aor = "28.7", s_out, s_calib_out;
  double s_heap_mm = 120;
  unsigned s_seed = 1;
  synth->add_option("--shear", s_shear, "shear angle(s) deg: BOTH or LEFT,RIGHT")->capture_default_str();
  synth->add_option("--aor", s_aor, "angle(s) of repose deg: BOTH or LEFT,RIGHT")->capture_default_str();
  synth->add_option("--heap-mm", s_heap_mm, "heap crest above the lower floor, mm")->capture_default_str();
  synth->add_option("--seed", s_seed, "random seed")->capture_default_str();
  synth->add_option("--out", s_out, "photo (.jpg or .png)")->required();
  synth->add_option("--calib-out", s_calib_out, "calibration TOML of the photo")->required();

  auto* sheap = app.add_subcommand("synth-heap", "write a synthetic particle snapshot with known angles (run file, dump)");
  std::string h_shear = "78.57", h_aor = "28.7", h_out, h_dump;
  double h_radius_mm = 3.0;
  sheap->add_option("--shear", h_shear, "shear angle(s) deg: BOTH or LEFT,RIGHT")->capture_default_str();
  sheap->add_option("--aor", h_aor, "angle(s) of repose deg: BOTH or LEFT,RIGHT")->capture_default_str();
  sheap->add_option("--radius-mm", h_radius_mm, "particle radius, mm")->capture_default_str();
  sheap->add_option("--out", h_out, "run file (.h5)")->required();
  sheap->add_option("--dump", h_dump, "also a LIGGGHTS dump of the same particles");

  auto* render = app.add_subcommand("render", "render a particle snapshot as a photo through the calibration's camera");
  std::string r_in, r_out, r_calib_out;
  render->add_option("input", r_in, "run file or dump")->required();
  render->add_option("--out", r_out, "image (.png)")->required();
  render->add_option("--calib-out", r_calib_out, "calibration TOML valid for the rendered image");

  auto* fig8 = app.add_subcommand("fig8", "paper Figure 8: photo and simulation side by side with fitted lines");
  std::string f_photo, f_sim, f_out;
  fig8->add_option("--photo", f_photo, "experiment photo")->required();
  fig8->add_option("--sim", f_sim, "simulation run file or dump")->required();
  fig8->add_option("--out", f_out, "output PNG")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? dd::kExitOk : dd::kExitConfigError;
  }

  int worst = dd::kExitOk;
  try {
    const auto [lo, hi] = parse_pair(co.fit_range, "--fit-range");
    mo.photo.fit.range_lo = lo;
    mo.photo.fit.range_hi = hi;
    mo.photo.fit.validate();
    mo.bands.depth_region = pp::parse_depth_region(co.depth_region, "--depth-region");
    mo.bands.validate();
    if (!co.frame_offset.empty()) mo.frame_offset_m = parse_frame_offset(co.frame_offset);
    mo.case_path = co.case_path;
    mo.calib_path = co.calib_path;
    mo.snapshot = co.snapshot;
    if (co.opening_mm > 0) mo.opening_mm = co.opening_mm;
    mo.mode = mode == "drum" ? pp::Mode::drum : mode == "roi" ? pp::Mode::roi : pp::Mode::drawdown;
    if (mo.mode == pp::Mode::roi && mo.roi.empty()) throw pp::InputError("--roi", "roi mode needs --roi");

    if (*synth) {
      pp::SyntheticScene sc;
      if (!co.case_path.empty()) sc.geometry = pp::load_case_geometry(co.case_path);
      if (co.opening_mm > 0) sc.geometry.slot_width_m = 1e-3 * co.opening_mm;
      std::tie(sc.shear_left_deg, sc.shear_right_deg) = parse_pair(s_shear, "--shear");
      std::tie(sc.aor_left_deg, sc.aor_right_deg) = parse_pair(s_aor, "--aor");
      sc.heap_height_m = 1e-3 * s_heap_mm;
      pp::SyntheticPhotoOptions po;
      po.seed = s_seed;
      const pp::SyntheticPhoto ph = pp::render_synthetic_photo(sc, po);
      refuse_clash(s_out, {s_calib_out, co.case_path}, "--out");
      refuse_clash(s_calib_out, {co.case_path}, "--calib-out");
      dd::io::OutputSet outputs;  // photo and calibration together or not at all
      stage(outputs, s_calib_out, pp::calibration_text(ph.calibration));
      stage(outputs, s_out, pp::encode_image(s_out, ph.image, 95));
      outputs.commit();
      std::cout << "wrote " << s_out << " and " << s_calib_out << "\n";
      return 0;
    }
    if (*sheap) {
      pp::SyntheticScene sc;
      if (!co.case_path.empty()) sc.geometry = pp::load_case_geometry(co.case_path);
      if (co.opening_mm > 0) sc.geometry.slot_width_m = 1e-3 * co.opening_mm;
      std::tie(sc.shear_left_deg, sc.shear_right_deg) = parse_pair(h_shear, "--shear");
      std::tie(sc.aor_left_deg, sc.aor_right_deg) = parse_pair(h_aor, "--aor");
      const pp::Particles p = pp::synthetic_heap(sc, 1e-3 * h_radius_mm, 1);
      refuse_clash(h_out, {h_dump, co.case_path}, "--out");
      refuse_clash(h_dump, {co.case_path}, "--dump");
      dd::io::OutputSet outputs;  // run file and dump together or not at all
      stage(outputs, h_out, pp::run_file_bytes(sc.geometry, {{"end", 0.0, p}}, 0.0, "flow"));
      if (!h_dump.empty()) stage(outputs, h_dump, pp::liggghts_dump_text(p, 0));
      outputs.commit();
      std::cout << "wrote " << h_out << " (" << p.size() << " particles)\n";
      return 0;
    }
    if (*render) {
      dd::ApparatusGeometry g;
      const pp::Particles p = load_particles(r_in, co.snapshot, &g, mo.frame_offset_m);
      if (!co.case_path.empty()) g = pp::load_case_geometry(co.case_path);
      pp::Calibration used;
      const pp::Calibration cam = co.calib_path.empty() ? pp::Calibration{} : pp::load_calibration(co.calib_path);
      const cv::Mat img = pp::render_snapshot(p, g, co.calib_path.empty() ? nullptr : &cam, {}, &used);
      used.geometry = g;
      refuse_clash(r_out, {r_in, r_calib_out, co.case_path, co.calib_path}, "--out");
      refuse_clash(r_calib_out, {r_in, co.case_path, co.calib_path}, "--calib-out");
      dd::io::OutputSet outputs;
      stage(outputs, r_out, pp::encode_image(r_out, img));
      if (!r_calib_out.empty()) stage(outputs, r_calib_out, pp::calibration_text(used));
      outputs.commit();
      std::cout << "wrote " << r_out << "\n";
      return 0;
    }
    if (*fig8) {
      if (co.calib_path.empty()) throw pp::InputError("fig8", "needs --calib for the photo (also the sim camera)");
      const pp::Calibration cal = pp::load_calibration(co.calib_path);
      dd::ApparatusGeometry g = cal.geometry.value_or(dd::ApparatusGeometry{});
      if (!co.case_path.empty()) g = pp::load_case_geometry(co.case_path);
      if (co.opening_mm > 0) g.slot_width_m = 1e-3 * co.opening_mm;
      const cv::Mat photo = pp::load_image(f_photo);
      const pp::PhotoMeasurement pm = pp::measure_photo(photo, cal, g, mo.photo, f_photo);
      dd::ApparatusGeometry sim_g = g;
      const pp::Particles p =
          load_particles(f_sim, co.snapshot, pp::looks_like_hdf5(f_sim) ? &sim_g : nullptr, mo.frame_offset_m);
      const cv::Mat sim = pp::render_snapshot(p, sim_g, &cal, photo.size(), nullptr);
      const pp::PhotoMeasurement sm = pp::measure_photo(sim, cal, sim_g, mo.photo, f_sim);
      const cv::Mat fig = pp::side_by_side(pp::annotate_drawdown(photo, cal, pm.angles, "experiment"), "experiment: " + fs::path(f_photo).filename().string(),
                                           pp::annotate_drawdown(sim, cal, sm.angles, "simulation"), "simulation: " + fs::path(f_sim).filename().string());
      refuse_clash(f_out, {f_photo, f_sim, co.case_path, co.calib_path}, "--out");
      pp::save_image(f_out, fig);
      std::cout << "wrote " << f_out << "\n";
      return 0;
    }

    if (inputs.empty()) throw pp::InputError("dem-angles", "no inputs given (see --help)");
    const std::vector<std::string> files = pp::expand_inputs(inputs);
    if (files.empty()) throw pp::InputError(inputs.front(), "no run files, dumps or images found");
    if (!annotate.empty() && files.size() > 1) throw pp::InputError("--annotate", "one input only; use --out-dir for many");
    if (!out_dir.empty()) {
      std::error_code ec;
      fs::create_directories(out_dir, ec);
      if (ec) throw pp::IoError(out_dir, "cannot create output folder");
      if (csv.empty()) csv = (fs::path(out_dir) / "angles.csv").string();
      if (json.empty()) json = (fs::path(out_dir) / "angles.json").string();
    }
    // Outputs must not overwrite inputs (--csv r.h5 would destroy the run file).
    std::vector<std::string> inputs_used = files;
    inputs_used.push_back(co.case_path);
    inputs_used.push_back(co.calib_path);
    const std::string by_opening =
        csv.empty() ? "" : (fs::path(csv).parent_path() / (fs::path(csv).stem().string() + "_by_opening.csv")).string();
    refuse_clash(csv, inputs_used, "--csv");
    refuse_clash(by_opening, inputs_used, "the aggregate CSV");
    refuse_clash(json, inputs_used, "--json");
    refuse_clash(annotate, inputs_used, "--annotate");
    // Every output of the batch (annotated PNGs, CSVs, JSON) is staged and published together at the end: a batch
    // that fails leaves none of them.
    dd::io::OutputSet outputs;
    std::vector<pp::ResultRow> rows;
    for (const auto& f : files) {
      pp::MeasureOptions o = mo;
      std::string png;
      if (!annotate.empty()) png = annotate;
      else if (!out_dir.empty()) png = (fs::path(out_dir) / (fs::path(f).stem().string() + "_annotated.png")).string();
      refuse_clash(png, inputs_used, "the annotated image");
      if (!png.empty()) o.annotate_path = pp::temp_path_for(png);
      try {
        const auto r = pp::measure_file(f, o);
        if (!png.empty() && fs::exists(o.annotate_path)) outputs.adopt(o.annotate_path, png);
        for (const std::string& note : pp::measurement_notes(r)) std::cerr << "dem-angles: " << note << "\n";
        rows.insert(rows.end(), r.begin(), r.end());
      } catch (const pp::Error& e) {
        if (!png.empty()) {
          std::error_code ec;
          fs::remove(o.annotate_path, ec);
        }
        if (!keep_going) throw;
        std::cerr << "dem-angles: skipped: " << e.what() << "\n";
        worst = std::max(worst, e.exit_code());
      }
    }
    const auto agg = pp::aggregate_by_opening(rows);
    if (!csv.empty()) {
      stage(outputs, csv, pp::rows_to_csv(rows));
      stage(outputs, by_opening, pp::aggregate_to_csv(agg));
    }
    if (!json.empty()) stage(outputs, json, pp::to_json(rows, agg));
    outputs.commit();
    std::cout << pp::to_console(rows, agg);
  } catch (const std::exception& e) {
    return dd::report_error("dem-angles", e);  // docs/errors.md
  }
  return worst;
}
