#include <catch2/catch.hpp>

#include "postproc/drawdown/drawdown_fit.hpp"
#include "postproc/errors.hpp"
#include "postproc/particles/particle_profiles.hpp"
#include "postproc/particles/synthetic_heap.hpp"

using namespace dd::postproc;

namespace {
DrawdownAngles measure(const Particles& p, const dd::ApparatusGeometry& g) {
  return fit_drawdown(profiles_from_particles(p, g, BandOptions{}), g, FitOptions{});
}
}  // namespace

TEST_CASE("particle banding recovers known crater and heap slopes within 0.5 deg", "[postproc][particles]") {
  SyntheticScene sc;
  sc.shear_left_deg = 77.5;  // paper Table 3, 120 mm and 150 mm
  sc.shear_right_deg = 83.0;
  sc.aor_left_deg = 35.1;
  sc.aor_right_deg = 40.35;
  const Particles p = synthetic_heap(sc, 0.003, 7);
  const DrawdownAngles a = measure(p, sc.geometry);
  CHECK(a.get(Quantity::shear, Side::left).angle_deg == Approx(77.5).margin(0.5));
  CHECK(a.get(Quantity::shear, Side::right).angle_deg == Approx(83.0).margin(0.5));
  CHECK(a.get(Quantity::aor, Side::left).angle_deg == Approx(35.1).margin(0.5));
  CHECK(a.get(Quantity::aor, Side::right).angle_deg == Approx(40.35).margin(0.5));
  for (const auto& s : a.sides) {
    CHECK(s.flag.empty());
    CHECK(s.r2 > 0.95);
    CHECK(s.n_points >= 8);
  }
}

TEST_CASE("an isolated particle above the heap does not change the angle", "[postproc][particles]") {
  SyntheticScene sc;
  Particles p = synthetic_heap(sc, 0.003, 3);
  const double before = measure(p, sc.geometry).get(Quantity::aor, Side::left).angle_deg;
  p.position_m.emplace_back(-0.10, 0.0, -0.30);  // a stray grain in mid-air above the left flank
  p.radius_m.push_back(0.003);
  CHECK(measure(p, sc.geometry).get(Quantity::aor, Side::left).angle_deg == Approx(before).margin(1e-9));
}

TEST_CASE("arching: small AOR with heap_too_small, shear n/a with no_crater", "[postproc][particles]") {
  SyntheticScene sc;
  sc.geometry.slot_width_m = 0.09;
  const Particles p = synthetic_heap(sc, 0.003, 5, true);
  const DrawdownAngles a = measure(p, sc.geometry);
  for (Side s : {Side::left, Side::right}) {
    const SideAngle& aor = a.get(Quantity::aor, s);
    CHECK(aor.flag == "heap_too_small");
    REQUIRE(aor.valid());
    CHECK(aor.angle_deg < 5.0);
    CHECK(a.get(Quantity::shear, s).flag == "no_crater");
    CHECK_FALSE(a.get(Quantity::shear, s).valid());
  }
}

TEST_CASE("bad fit and band options are rejected with the option named", "[postproc][particles]") {
  FitOptions f;
  f.range_lo = 0.9;
  f.range_hi = 0.2;
  CHECK_THROWS_WITH(f.validate(), Catch::Contains("fit range"));
  BandOptions b;
  b.band_width_diameters = 0;
  CHECK_THROWS_AS(b.validate(), InputError);
  CHECK_THROWS_AS(profiles_from_particles(Particles{}, dd::ApparatusGeometry{}, BandOptions{}), InputError);
}
