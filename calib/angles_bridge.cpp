#include "angles_bridge.hpp"

#include "errors.hpp"
#include "postproc/batch/measure.hpp"
#include "postproc/errors.hpp"

namespace dd::calib {

AngleResult measure_angles(const std::string& run_h5, const AngleOptions& options) {
  namespace pp = dd::postproc;
  pp::DrawdownAngles a;
  try {
    pp::BandOptions bands;
    bands.band_width_diameters = options.band_width_diameters;
    bands.slice_thickness_diameters = options.slice_thickness_diameters;
    bands.validate();
    a = pp::measure_run_angles(run_h5, "", {}, bands);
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
