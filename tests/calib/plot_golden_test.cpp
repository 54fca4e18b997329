// Image regression of the dem-iso figures rendered from the checked-in fixture tests/golden/iso_fixture.csv.
// Tolerance: mean absolute channel difference < 2/255 and < 0.5 % of pixels differing by > 64 in any channel.
// On mismatch a diff image is written next to the rendered one in the build folder.
// Regenerate the goldens with scripts/regen-goldens.sh (sets DD_REGEN_GOLDENS=1).
#include <cairo.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "calib/plot/plot.hpp"
#include "calib/plot/report.hpp"
#include "calib/surface/iso.hpp"

using namespace dd::calib;
namespace fs = std::filesystem;

namespace {

const fs::path kGolden = fs::path(DD_SOURCE_DIR) / "tests" / "golden";
const fs::path kOut = fs::path(DD_BINARY_DIR) / "tests" / "calib" / "golden_out";

struct Diff {
  double mean_abs = 1;   ///< mean |difference| per channel, 0..1
  double frac_big = 1;   ///< fraction of pixels with a channel difference > 64/255
  bool same_size = false;
};

Diff compare(const fs::path& a, const fs::path& b, const fs::path& diff_png) {
  Diff d;
  cairo_surface_t* sa = cairo_image_surface_create_from_png(a.c_str());
  cairo_surface_t* sb = cairo_image_surface_create_from_png(b.c_str());
  const int w = cairo_image_surface_get_width(sa), h = cairo_image_surface_get_height(sa);
  if (cairo_surface_status(sa) == CAIRO_STATUS_SUCCESS && cairo_surface_status(sb) == CAIRO_STATUS_SUCCESS &&
      w == cairo_image_surface_get_width(sb) && h == cairo_image_surface_get_height(sb) && w > 0) {
    d.same_size = true;
    cairo_surface_t* sd = cairo_image_surface_create(CAIRO_FORMAT_RGB24, w, h);
    const unsigned char *pa = cairo_image_surface_get_data(sa), *pb = cairo_image_surface_get_data(sb);
    unsigned char* pd = cairo_image_surface_get_data(sd);
    const int st = cairo_image_surface_get_stride(sa), sdst = cairo_image_surface_get_stride(sd);
    double sum = 0;
    size_t big = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        int worst = 0;
        for (int c = 0; c < 3; ++c) {
          const int v = std::abs(int(pa[y * st + 4 * x + c]) - int(pb[y * st + 4 * x + c]));
          sum += v;
          worst = std::max(worst, v);
          pd[y * sdst + 4 * x + c] = static_cast<unsigned char>(255 - std::min(255, 4 * v));
        }
        big += worst > 64;
      }
    d.mean_abs = sum / (3.0 * w * h * 255.0);
    d.frac_big = double(big) / (double(w) * h);
    cairo_surface_mark_dirty(sd);
    if (d.mean_abs >= 2.0 / 255 || d.frac_big >= 0.005) cairo_surface_write_to_png(sd, diff_png.c_str());
    cairo_surface_destroy(sd);
  }
  cairo_surface_destroy(sa);
  cairo_surface_destroy(sb);
  return d;
}

IsoResult fixture_result() {
  const auto runs = read_results_csv((kGolden / "iso_fixture.csv").string());
  const auto m = read_measurements((fs::path(DD_SOURCE_DIR) / "data" / "paper" / "measurements.toml").string());
  return analyse(runs, m, IsoOptions{});
}

}  // namespace

TEST_CASE("fixture analysis finds the planted overlap near mu_pp 0.7, mu_r 0.8 at 700 kJ/m3", "[iso][fixture]") {
  const IsoResult r = fixture_result();
  REQUIRE(r.ceds.size() == 2);
  const CedResult& c = r.ceds[1];
  CHECK(c.ced_j_m3 == 7e5);
  CHECK(c.n_unstable == 1);
  CHECK(c.n_failed == 1);
  CHECK(c.verdict == OverlapVerdict::unique);
  CHECK(c.best.friction_pp == Approx(0.7).margin(0.05));
  CHECK(c.best.rolling_friction == Approx(0.8).margin(0.05));
  CHECK(c.best.in_overlap);
  for (const auto& rr : c.responses) {
    INFO(key_of(rr.target.observable) << " @ " << rr.slot_width_m << " LOO RMS " << rr.loo_rms);
    // Used targets are smooth with small noise: the LOO error must be well inside the band half-width.
    if (rr.has_data && rr.target.use) CHECK(rr.loo_rms < 0.3 * rr.target.half_width);
  }
  // Masked runs make the 150 mm grid incomplete: that opening falls back to the RBF.
  for (const auto& rr : c.responses)
    if (rr.slot_width_m == 0.15) CHECK(rr.surface == "rbf-tps");
  const std::string json = report_json(r);
  CHECK(json.find("\"verdict\": \"unique\"") != std::string::npos);
  CHECK(json.find("\"masked_ids\": [\"a-120-0-8\", \"a-150-6-2\"]") != std::string::npos);
}

TEST_CASE("figures match the golden PNGs", "[plot][golden]") {
  const IsoResult r = fixture_result();
  fs::create_directories(kOut);
  const CedResult& c = r.ceds[1];
  plot_overlap(c, r.field, (kOut / "ced700000_overlap").string());
  for (const auto& rr : c.responses)
    if (rr.slot_width_m == 0.15 && rr.target.observable != Observable::shear_angle) {
      const std::string stem = std::string("ced700000_") + key_of(rr.target.observable) + "_w150mm";
      plot_response(rr, c, r.field, (kOut / stem).string());
    }
  const bool regen = std::getenv("DD_REGEN_GOLDENS") != nullptr;
  for (const char* stem : {"ced700000_overlap", "ced700000_mass_loss_kg_w150mm", "ced700000_aor_deg_w150mm"}) {
    const fs::path got = kOut / (std::string(stem) + ".png"), want = kGolden / (std::string(stem) + ".png");
    REQUIRE(fs::exists(got));
    CHECK(fs::file_size(kOut / (std::string(stem) + ".svg")) > 1000);
    if (regen) {
      fs::copy_file(got, want, fs::copy_options::overwrite_existing);
      continue;
    }
    INFO("golden " << want << " (regenerate: scripts/regen-goldens.sh)");
    REQUIRE(fs::exists(want));
    const Diff d = compare(got, want, kOut / (std::string(stem) + ".diff.png"));
    CHECK(d.same_size);
    CHECK(d.mean_abs < 2.0 / 255);
    CHECK(d.frac_big < 0.005);
  }
}
