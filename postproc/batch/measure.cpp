#include "postproc/batch/measure.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <regex>

#include "postproc/errors.hpp"
#include "postproc/image/annotate.hpp"
#include "postproc/image/image_io.hpp"
#include "postproc/image/render_snapshot.hpp"
#include "postproc/io/case_geometry.hpp"
#include "postproc/io/liggghts_dump.hpp"
#include "postproc/io/run_file.hpp"

namespace dd::postproc {

namespace fs = std::filesystem;

namespace {

std::vector<ResultRow> rows_from(const DrawdownAngles& a, const std::string& file, const std::string& kind,
                                 double opening_mm, std::optional<double> mass_loss,
                                 std::optional<std::size_t> particles = std::nullopt,
                                 std::optional<std::size_t> outside = std::nullopt) {
  std::vector<ResultRow> out;
  for (const SideAngle& s : a.sides) {
    ResultRow r;
    r.file = file;
    r.kind = kind;
    r.quantity = to_string(s.quantity);
    r.side = to_string(s.side);
    r.opening_mm = opening_mm;
    r.angle_deg = s.angle_deg;
    r.uncertainty_deg = s.uncertainty_deg;
    r.r2 = s.r2;
    r.n_points = s.n_points;
    r.flag = s.flag;
    r.mass_loss_kg = mass_loss;
    r.particles = particles;
    r.particles_outside = outside;
    out.push_back(r);
  }
  return out;
}

std::vector<ResultRow> measure_particles(const Particles& p, ApparatusGeometry g, const std::string& file,
                                         const std::string& kind, const MeasureOptions& o,
                                         std::optional<double> mass_loss) {
  if (o.opening_mm) g.slot_width_m = 1e-3 * *o.opening_mm;
  const DrawdownAngles a = fit_drawdown(profiles_from_particles(p, g, o.bands), g, o.photo.fit);
  if (!o.annotate_path.empty()) {
    Calibration cam;
    const cv::Mat view = render_snapshot(p, g, nullptr, {}, &cam);
    save_image(o.annotate_path, annotate_drawdown(view, cam, a, fs::path(file).filename().string()));
  }
  return rows_from(a, file, kind, 1000.0 * g.slot_width_m, mass_loss, p.size(), count_outside_apparatus(p, g));
}

bool is_input_file(const fs::path& p) {
  const std::string name = p.filename().string();
  if (name.empty() || name[0] == '.' || name.find(".part") != std::string::npos) return false;
  const std::string ext = p.extension().string();
  return ext == ".h5" || ext == ".hdf5" || has_image_extension(name) || looks_like_liggghts_dump(p.string());
}

}  // namespace

std::optional<double> opening_from_name(const std::string& path) {
  static const std::regex re("([0-9]+(\\.[0-9]+)?)[ _-]?mm", std::regex::icase);
  std::smatch m;
  const std::string name = fs::path(path).filename().string();
  if (std::regex_search(name, m, re)) return std::stod(m[1].str());
  return std::nullopt;
}

bool sparse_fit(const ResultRow& r) {
  if (r.quantity != "shear" && r.quantity != "aor") return false;
  if (r.flag == "too_few_points") return true;
  return r.flag.empty() && std::isfinite(r.angle_deg) && r.n_points < kMinStableFitPoints;
}

std::vector<std::string> measurement_notes(const std::vector<ResultRow>& rows) {
  std::vector<std::string> out;
  if (rows.empty()) return out;
  const ResultRow& first = rows.front();
  if (first.particles && first.particles_outside && *first.particles_outside > 0) {
    char pct[32];
    std::snprintf(pct, sizeof pct, "%.3g", 100.0 * static_cast<double>(*first.particles_outside) /
                                               static_cast<double>(std::max<std::size_t>(1, *first.particles)));
    out.push_back("note: " + first.file + ": " + std::to_string(*first.particles_outside) + " of " +
                  std::to_string(*first.particles) + " particles (" + pct +
                  " %) outside the apparatus, not measured (see --frame-offset)");
  }
  for (const ResultRow& r : rows) {
    if (!sparse_fit(r)) continue;
    const std::string what = (r.quantity == "shear" ? "crater wall " : "heap flank ") + r.side;
    if (r.flag == "too_few_points")
      out.push_back("warning: " + r.file + ": " + what + ": too few points to fit (fewer than 4), angle n/a");
    else
      out.push_back("warning: " + r.file + ": " + what + " fitted on " + std::to_string(r.n_points) +
                    " points (fewer than " + std::to_string(kMinStableFitPoints) + "): the angle is not stable");
  }
  return out;
}

std::vector<std::string> expand_inputs(const std::vector<std::string>& paths) {
  std::vector<std::string> out;
  for (const auto& p : paths) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      std::vector<std::string> inside;
      for (const auto& e : fs::directory_iterator(p, ec))
        if (e.is_regular_file() && is_input_file(e.path())) inside.push_back(e.path().string());
      std::sort(inside.begin(), inside.end());
      out.insert(out.end(), inside.begin(), inside.end());
    } else if (fs::exists(p, ec)) {
      out.push_back(p);
    } else {
      throw IoError(p, "no such file or folder");
    }
  }
  return out;
}

std::vector<ResultRow> measure_file(const std::string& path, const MeasureOptions& o) {
  if (!fs::exists(path)) throw IoError(path, "no such file");
  const std::string name = fs::path(path).filename().string();
  if (has_image_extension(path)) {
    const cv::Mat img = load_image(path);
    if (o.mode != Mode::drawdown) {
      const SurfaceAngle s = o.mode == Mode::drum ? measure_drum(img, o.surface, path)
                                                  : measure_surface_in_roi(img, Roi::parse(o.roi), o.surface, path);
      if (!o.annotate_path.empty()) save_image(o.annotate_path, annotate_surface(img, s, name));
      ResultRow r;
      r.file = path;
      r.kind = o.mode == Mode::drum ? "drum" : "roi";
      r.quantity = "surface";
      r.side = "-";
      r.angle_deg = s.angle_deg;
      r.uncertainty_deg = s.uncertainty_deg;
      r.r2 = s.r2;
      r.n_points = s.n_points;
      if (auto op = o.opening_mm ? o.opening_mm : opening_from_name(path)) r.opening_mm = *op;
      return {r};
    }
    if (o.calib_path.empty()) throw InputError(path, "a photo needs --calib CALIB.toml (pixel -> apparatus points)");
    const Calibration cal = load_calibration(o.calib_path);
    ApparatusGeometry g = !o.case_path.empty() ? load_case_geometry(o.case_path) : cal.geometry.value_or(ApparatusGeometry{});
    if (auto op = o.opening_mm ? o.opening_mm : opening_from_name(path)) g.slot_width_m = 1e-3 * *op;
    const PhotoMeasurement m = measure_photo(img, cal, g, o.photo, path);
    if (!o.annotate_path.empty()) save_image(o.annotate_path, annotate_drawdown(img, cal, m.angles, name));
    return rows_from(m.angles, path, "photo", 1000.0 * g.slot_width_m, std::nullopt);
  }
  if (looks_like_hdf5(path)) {
    const RunSnapshot s = read_run_file(path, o.snapshot);
    const ApparatusGeometry g = o.case_path.empty() ? s.geometry : load_case_geometry(o.case_path);
    return measure_particles(s.particles, g, path, "run", o, s.mass_loss_kg);
  }
  if (looks_like_liggghts_dump(path)) {
    long step = -1;
    if (!o.snapshot.empty()) {
      char* end = nullptr;
      step = std::strtol(o.snapshot.c_str(), &end, 10);
      if (*end != '\0') throw InputError(path, "--snapshot for a dump must be a timestep number, got '" + o.snapshot + "'");
    }
    DumpFrame f = read_liggghts_dump(path, step);
    apply_frame_offset(f.particles, o.frame_offset_m);
    const ApparatusGeometry g = o.case_path.empty() ? ApparatusGeometry{} : load_case_geometry(o.case_path);
    return measure_particles(f.particles, g, path, "dump", o, std::nullopt);
  }
  if (fs::file_size(path) == 0) throw InputError(path, "empty file");
  throw InputError(path, "unknown input: not an HDF5 run file, a LIGGGHTS dump (ITEM: TIMESTEP) or a PNG/JPEG/BMP image");
}

}  // namespace dd::postproc

namespace dd::postproc {

DrawdownAngles measure_run_angles(const std::string& run_h5, const std::string& snapshot, const FitOptions& fit,
                                  const BandOptions& bands) {
  const RunSnapshot s = read_run_file(run_h5, snapshot);
  return fit_drawdown(profiles_from_particles(s.particles, s.geometry, bands), s.geometry, fit);
}

}  // namespace dd::postproc
