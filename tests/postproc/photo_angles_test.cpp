#include <catch2/catch.hpp>

#include <filesystem>

#include "postproc/batch/measure.hpp"
#include "postproc/image/image_io.hpp"
#include "postproc/image/photo_profiles.hpp"
#include "postproc/image/synthetic_photo.hpp"
#include "tests/postproc/test_helpers.hpp"

using namespace dd::postproc;

TEST_CASE("synthetic photos: shear angles and AOR from 20 to 85 deg recovered within 1 deg", "[postproc][photo]") {
  struct Case {
    double shear_l, shear_r, aor_l, aor_r, heap_mm;
    unsigned seed;
  };
  const Case cases[] = {{78.57, 84.51, 28.7, 30.1, 110, 1},
                        {85.0, 60.0, 20.0, 45.0, 100, 2},
                        {40.0, 30.0, 60.0, 35.0, 150, 3},
                        {70.0, 50.0, 52.0, 24.0, 120, 4}};
  for (const Case& c : cases) {
    SyntheticScene sc;
    sc.shear_left_deg = c.shear_l;
    sc.shear_right_deg = c.shear_r;
    sc.aor_left_deg = c.aor_l;
    sc.aor_right_deg = c.aor_r;
    sc.heap_height_m = 1e-3 * c.heap_mm;
    SyntheticPhotoOptions po;
    po.seed = c.seed;
    const SyntheticPhoto ph = render_synthetic_photo(sc, po);
    const PhotoMeasurement m = measure_photo(ph.image, ph.calibration, sc.geometry, PhotoOptions{}, "synthetic");
    INFO("case seed " << c.seed);
    CHECK(m.angles.get(Quantity::shear, Side::left).angle_deg == Approx(c.shear_l).margin(1.0));
    CHECK(m.angles.get(Quantity::shear, Side::right).angle_deg == Approx(c.shear_r).margin(1.0));
    CHECK(m.angles.get(Quantity::aor, Side::left).angle_deg == Approx(c.aor_l).margin(1.0));
    CHECK(m.angles.get(Quantity::aor, Side::right).angle_deg == Approx(c.aor_r).margin(1.0));
    for (const auto& s : m.angles.sides) {
      CHECK(s.uncertainty_deg > 0.0);
      CHECK(s.uncertainty_deg < 1.0);
    }
  }
}

TEST_CASE("photo through files: calibration TOML, opening from the name, annotated PNG", "[postproc][photo]") {
  const std::string dir = test::fresh_dir("photo_files");
  SyntheticScene sc;
  sc.geometry.slot_width_m = 0.12;
  const SyntheticPhoto ph = render_synthetic_photo(sc, SyntheticPhotoOptions{});
  save_image(dir + "/wetsand_120mm_1.jpg", ph.image, 90);
  Calibration cal = ph.calibration;
  cal.geometry.reset();  // geometry must come from the defaults + the 120 mm in the name
  save_calibration(dir + "/calib.toml", cal);
  MeasureOptions o;
  o.calib_path = dir + "/calib.toml";
  o.annotate_path = dir + "/annotated.png";
  const auto rows = measure_file(dir + "/wetsand_120mm_1.jpg", o);
  REQUIRE(rows.size() == 4);
  CHECK(rows[0].opening_mm == Approx(120));
  CHECK(rows[0].angle_deg == Approx(78.57).margin(1.0));
  CHECK(rows[2].angle_deg == Approx(28.7).margin(1.0));
  CHECK(std::filesystem::file_size(dir + "/annotated.png") > 10000);
  CHECK(load_image(dir + "/annotated.png").size() == ph.image.size());
}
