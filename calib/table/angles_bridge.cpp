#include "calib/table/angles_bridge.hpp"

#include <hdf5.h>

#include <cmath>
#include <vector>

#include "calib/errors.hpp"
#include "postproc/drawdown/drawdown_fit.hpp"
#include "postproc/errors.hpp"
#include "postproc/io/run_file.hpp"
#include "postproc/particles/particle_profiles.hpp"

namespace dd::calib {

namespace {

/// /snapshots/<name>/velocity_m_s as |v| per particle (m/s), in file order; empty when absent or unreadable.
std::vector<double> speeds(const std::string& run_h5, const std::string& snapshot) {
  H5E_auto2_t old_fn;
  void* old_data;
  H5Eget_auto2(H5E_DEFAULT, &old_fn, &old_data);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  std::vector<double> out;
  const hid_t f = H5Fopen(run_h5.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const std::string path = "/snapshots/" + snapshot + "/velocity_m_s";
  if (f >= 0 && H5Lexists(f, "snapshots", H5P_DEFAULT) > 0 && H5Lexists(f, ("/snapshots/" + snapshot).c_str(), H5P_DEFAULT) > 0 &&
      H5Lexists(f, path.c_str(), H5P_DEFAULT) > 0) {
    const hid_t d = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
    const hid_t sp = H5Dget_space(d);
    const hssize_t n = H5Sget_simple_extent_npoints(sp);
    std::vector<double> v(n > 0 ? static_cast<size_t>(n) : 0);
    if (n > 0 && n % 3 == 0 && H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0)
      for (size_t i = 0; i + 2 < v.size(); i += 3) out.push_back(std::sqrt(v[i] * v[i] + v[i + 1] * v[i + 1] + v[i + 2] * v[i + 2]));
    H5Sclose(sp);
    H5Dclose(d);
  }
  if (f >= 0) H5Fclose(f);
  H5Eset_auto2(H5E_DEFAULT, old_fn, old_data);
  return out;
}

}  // namespace

AngleResult measure_angles(const std::string& run_h5, const AngleOptions& options) {
  namespace pp = dd::postproc;
  pp::DrawdownAngles a;
  try {
    pp::BandOptions bands;
    bands.band_width_diameters = options.band_width_diameters;
    bands.slice_thickness_diameters = options.slice_thickness_diameters;
    bands.validate();
    pp::RunSnapshot s = pp::read_run_file(run_h5, "");
    if (std::isfinite(options.max_speed_m_s)) {
      const std::vector<double> v = speeds(run_h5, s.snapshot_name);
      if (v.size() == s.particles.size()) {  // same file order as position_m
        pp::Particles kept;
        kept.source = s.particles.source;
        for (size_t i = 0; i < v.size(); ++i) {
          if (v[i] > options.max_speed_m_s) continue;
          kept.position_m.push_back(s.particles.position_m[i]);
          kept.radius_m.push_back(s.particles.radius_m[i]);
        }
        if (kept.size() > 0) s.particles = std::move(kept);
      }
    }
    a = pp::fit_drawdown(pp::profiles_from_particles(s.particles, s.geometry, bands), s.geometry, pp::FitOptions{});
  } catch (const pp::Error& e) {
    throw RunError(std::string("angles: ") + e.what());  // what() names the file
  }
  AngleResult r;
  auto side = [&](pp::Quantity q, pp::Side s) -> double {
    const pp::SideAngle& v = a.get(q, s);
    if (!v.flag.empty()) {
      if (!r.flags.empty()) r.flags += ";";
      r.flags += std::string(pp::to_string(q)) + "_" + pp::to_string(s) + ":" + v.flag;
    }
    return v.angle_deg;  // NaN when postproc reports n/a (e.g. no_crater)
  };
  r.shear_angle_left_deg = side(pp::Quantity::shear, pp::Side::left);
  r.shear_angle_right_deg = side(pp::Quantity::shear, pp::Side::right);
  r.aor_left_deg = side(pp::Quantity::aor, pp::Side::left);
  r.aor_right_deg = side(pp::Quantity::aor, pp::Side::right);
  return r;
}

}  // namespace dd::calib
