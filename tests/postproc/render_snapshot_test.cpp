#include <catch2/catch.hpp>

#include "postproc/drawdown/drawdown_fit.hpp"
#include "postproc/image/annotate.hpp"
#include "postproc/image/photo_profiles.hpp"
#include "postproc/image/render_snapshot.hpp"
#include "postproc/particles/particle_profiles.hpp"
#include "postproc/particles/synthetic_heap.hpp"

using namespace dd::postproc;

TEST_CASE("a snapshot rendered through the photo camera measures like the particles", "[postproc][render]") {
  SyntheticScene sc;
  sc.shear_left_deg = 80;
  sc.shear_right_deg = 72;
  sc.aor_left_deg = 33;
  sc.aor_right_deg = 27;
  const Particles p = synthetic_heap(sc, 0.003, 21);
  const SyntheticPhoto cam = render_synthetic_photo(sc, SyntheticPhotoOptions{});  // the camera of a photo
  Calibration used;
  const cv::Mat sim = render_snapshot(p, sc.geometry, &cam.calibration, {}, &used);
  REQUIRE(sim.size() == cam.image.size());
  const PhotoMeasurement m = measure_photo(sim, used, sc.geometry, PhotoOptions{}, "render");
  const DrawdownAngles a = fit_drawdown(profiles_from_particles(p, sc.geometry, {}), sc.geometry, {});
  for (std::size_t i = 0; i < 4; ++i) {
    INFO(to_string(a.sides[i].quantity) << " " << to_string(a.sides[i].side));
    CHECK(m.angles.sides[i].angle_deg == Approx(a.sides[i].angle_deg).margin(1.5));
  }
  const cv::Mat fig = side_by_side(annotate_drawdown(cam.image, cam.calibration, m.angles, "photo"), "photo",
                                   annotate_drawdown(sim, used, m.angles, "sim"), "simulation");
  CHECK(fig.cols > 2 * cam.image.cols);
}
