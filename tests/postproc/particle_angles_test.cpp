#include <catch2/catch.hpp>

#include <cmath>
#include <random>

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

namespace {
/// The particles of `p` whose centre lies in [y0, y1), with their radii.
Particles depth_part(const Particles& p, double y0, double y1) {
  Particles out;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.position_m[i].y() >= y0 && p.position_m[i].y() < y1) {
      out.position_m.push_back(p.position_m[i]);
      out.radius_m.push_back(p.radius_m[i]);
    }
  return out;
}
void append(Particles& to, const Particles& from) {
  to.position_m.insert(to.position_m.end(), from.position_m.begin(), from.position_m.end());
  to.radius_m.insert(to.radius_m.end(), from.radius_m.begin(), from.radius_m.end());
}
double shear_mean(const Particles& p, const dd::ApparatusGeometry& g, DepthRegion region) {
  BandOptions b;
  b.depth_region = region;
  const DrawdownAngles a = fit_drawdown(profiles_from_particles(p, g, b), g, FitOptions{});
  return 0.5 * (a.get(Quantity::shear, Side::left).angle_deg + a.get(Quantity::shear, Side::right).angle_deg);
}
}  // namespace

TEST_CASE("depth regions: the front view reads the layer at the front wall, the bulk leaves out both wall layers",
          "[postproc][particles]") {
  // The front 6 mm (one diameter) of the upper box from a crater of 86 deg, the back 6 mm from one of 89 deg (layers
  // that adhesion holds on the walls where the bulk has left), the rest from one of 75 deg.
  const double r = 0.003, d = 2 * r;
  SyntheticScene front, back, bulk;
  front.shear_left_deg = front.shear_right_deg = 86.0;
  back.shear_left_deg = back.shear_right_deg = 89.0;
  bulk.shear_left_deg = bulk.shear_right_deg = 75.0;
  const dd::ApparatusGeometry& g = bulk.geometry;
  const double hd = 0.5 * g.upper_depth_m;
  Particles p = depth_part(synthetic_heap(front, r, 11), -1.0, -hd + d);
  append(p, depth_part(synthetic_heap(bulk, r, 12), -hd + d, hd - d));
  append(p, depth_part(synthetic_heap(back, r, 13), hd - d, 1.0));
  p.source = "synthetic";
  CHECK(shear_mean(p, g, DepthRegion::front) == Approx(86.0).margin(1.0));
  CHECK(shear_mean(p, g, DepthRegion::bulk) == Approx(75.0).margin(0.5));
  // A cluster of touching particles high in the crater, away from every wall and from the bed (held up by a wall
  // elsewhere, or falling): not part of the bulk's bed.
  Particles with_cluster = p;
  for (int ix = -3; ix <= 3; ++ix)
    for (int iy = -5; iy <= 5; ++iy)
      for (int iz = 0; iz < 10; ++iz) {
        with_cluster.position_m.emplace_back(ix * d, iy * d, 0.17 + iz * d);
        with_cluster.radius_m.push_back(r);
      }
  CHECK(shear_mean(with_cluster, g, DepthRegion::bulk) == Approx(75.0).margin(0.5));
  // (over every slice, where nothing asks for the bed, the same cluster moves the crater's angle)
  CHECK(std::abs(shear_mean(with_cluster, g, DepthRegion::all) - shear_mean(p, g, DepthRegion::all)) > 1.0);
  // Every slice at once: the slices at the walls take the layers' innermost edge, which steepens the mean.
  CHECK(shear_mean(p, g, DepthRegion::all) > 76.5);
}

TEST_CASE("depth regions: the front bed reads the crater behind a sparse layer held on the Perspex",
          "[postproc][particles]") {
  // As in the full-size runs at AED = CED: a monolayer covering about 45 % of the front wall over the whole fill
  // height (random non-overlapping spheres touching the wall) in front of a bed whose crater walls stand at 70 deg.
  const double r = 0.003, d = 2 * r;
  SyntheticScene bed;
  bed.shear_left_deg = bed.shear_right_deg = 70.0;
  const dd::ApparatusGeometry& g = bed.geometry;
  const double hd = 0.5 * g.upper_depth_m, hw = 0.5 * g.upper_width_m, fill = 0.3;
  const Particles bed_only = depth_part(synthetic_heap(bed, r, 21), -hd + d, 1.0);
  Particles p = bed_only;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ux(-hw + r, hw - r), uz(r, fill);
  std::vector<Eigen::Vector2d> layer;
  const std::size_t wanted = static_cast<std::size_t>(0.45 * 2 * hw * fill / (M_PI * r * r));
  for (int tries = 0; layer.size() < wanted && tries < 200000; ++tries) {
    const Eigen::Vector2d c(ux(rng), uz(rng));
    bool free = true;
    for (const auto& o : layer) free = free && (o - c).squaredNorm() >= d * d;
    if (free) layer.push_back(c);
  }
  REQUIRE(layer.size() == wanted);
  for (const auto& c : layer) {
    p.position_m.emplace_back(c.x(), -hd + r, c.y());
    p.radius_m.push_back(r);
  }
  p.source = "synthetic";
  // The front view takes the layer's innermost edge: no crater wall at 70 deg.
  BandOptions front;
  front.depth_region = DepthRegion::front;
  const DrawdownAngles seen = fit_drawdown(profiles_from_particles(p, g, front), g, FitOptions{});
  for (Side s : {Side::left, Side::right}) {
    const double a = seen.get(Quantity::shear, s).angle_deg;
    CHECK((std::isnan(a) || std::abs(a - 70.0) > 5.0));
  }
  // Behind the layer (1 to 4 diameters from the wall) the bed's crater: the layer changes nothing there, and the
  // one slice read has the scatter of a single slice (69.2-72.2 deg over synthetic seeds 21-30 without the layer).
  Particles bed_named = bed_only;
  bed_named.source = "synthetic";
  CHECK(shear_mean(p, g, DepthRegion::front_bed) == Approx(shear_mean(bed_named, g, DepthRegion::front_bed)).margin(1e-9));
  CHECK(shear_mean(p, g, DepthRegion::front_bed) == Approx(70.0).margin(2.5));
  CHECK(shear_mean(p, g, DepthRegion::bulk) == Approx(70.0).margin(1.0));
  CHECK(parse_depth_region("front_bed", "--depth-region") == DepthRegion::front_bed);
  BandOptions b;
  b.front_bed_depth_diameters = 0;
  CHECK_THROWS_WITH(b.validate(), Catch::Contains("front_bed_depth_diameters"));
  b.front_bed_depth_diameters = 3;
  b.front_skip_diameters = -1;
  CHECK_THROWS_WITH(b.validate(), Catch::Contains("front_skip_diameters"));
}

TEST_CASE("depth regions: names parse, a bad name and a gap wider than the box are rejected", "[postproc][particles]") {
  CHECK(parse_depth_region("front", "--depth-region") == DepthRegion::front);
  CHECK(parse_depth_region("bulk", "--depth-region") == DepthRegion::bulk);
  CHECK(parse_depth_region("all", "--depth-region") == DepthRegion::all);
  CHECK_THROWS_WITH(parse_depth_region("middle", "--depth-region"), Catch::Contains("\"front\""));
  SyntheticScene sc;
  BandOptions b;
  b.depth_region = DepthRegion::bulk;
  b.wall_gap_diameters = 10;  // 2 x 60 mm of a 100 mm deep box
  CHECK_THROWS_WITH(profiles_from_particles(synthetic_heap(sc, 0.003, 5), sc.geometry, b),
                    Catch::Contains("leaves no depth"));
  b.wall_gap_diameters = -1;
  CHECK_THROWS_WITH(b.validate(), Catch::Contains("wall_gap_diameters"));
}
