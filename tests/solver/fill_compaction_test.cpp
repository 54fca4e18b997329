// fill.compaction (docs/case-file.md, "Filling, settling and packing reuse"): a cohesive fill settled under its own
// laws freezes loose; compacted first without cohesion (and here without friction) it reaches a dense random
// packing, then rests under the case's laws.
#include <catch2/catch.hpp>

#include "solver/case/case_file.hpp"
#include "solver/core/errors.hpp"
#include "solver/io/liggghts_export.hpp"
#include "solver/run/drawdown_run.hpp"
#include "solver/run/fill_compaction.hpp"

using namespace dd;

namespace {

CaseConfig small_case(std::vector<std::string> overrides) {
  return load_case(std::string(DD_SOURCE_DIR) + "/data/cases/small.toml", overrides);
}

RunResult settle_only(const CaseConfig& c) {
  RunOptions o;
  o.threads = 2;
  o.progress = false;
  return run_drawdown(c, o);
}

}  // namespace

TEST_CASE("fill compaction: no cohesion, and friction scaled by the factor (0: every friction term off)", "[fill]") {
  CaseConfig c = small_case({"contact.ced_j_m3=7e5", "walls.aed_j_m3=3e5", "walls.friction=0.4"});
  const CaseConfig half = compaction_case(c, 0.5);
  CHECK(half.contact.friction_pp == Approx(0.5 * c.contact.friction_pp));
  CHECK(half.contact.rolling_friction == Approx(0.5 * c.contact.rolling_friction));
  CHECK(half.contact.rolling_model == c.contact.rolling_model);
  CHECK(half.contact.ced_j_m3 == 0.0);
  CHECK(half.walls.friction == Approx(0.2));
  CHECK(half.wall_rolling(half.walls) == Approx(0.5 * c.wall_rolling(c.walls)));
  CHECK(half.wall_aed(half.walls) == 0.0);
  const CaseConfig f = compaction_case(c, 0.0);
  CHECK(f.contact.friction_pp == 0.0);
  CHECK(f.contact.rolling_friction == 0.0);
  CHECK(f.contact.rolling_model == RollingModel::kNone);
  CHECK(f.contact.cohesion_model == CohesionModel::kNone);
  CHECK(f.contact.ced_j_m3 == 0.0);
  CHECK(f.contact.capillary_model == CapillaryModel::kNone);
  for (const WallMaterial* w : {&f.walls, &f.walls_upper_box, &f.walls_flaps, &f.walls_lower_box}) {
    CHECK(w->friction == 0.0);
    CHECK(f.wall_aed(*w) == 0.0);
    CHECK(f.wall_rolling(*w) == 0.0);
  }
  // What the time step and the contact stiffness come from is unchanged.
  CHECK(f.particles.youngs_modulus_pa == c.particles.youngs_modulus_pa);
  CHECK(f.particles.restitution == c.particles.restitution);
  CHECK(f.particles.density_kg_m3 == c.particles.density_kg_m3);
}

TEST_CASE("fill compaction: a cohesive fill reaches the fill height only when compacted first", "[fill]") {
  // small.toml sizes its count for a solid fraction of 0.55 over fill_height_m = 0.12 m. A frictionless random
  // packing of spheres is denser than that (random close packing about 0.64, less near walls), so the compacted
  // bed must lie below 0.12 m, but above the 0.55 / 0.74 x 0.12 = 0.089 m of the densest packing possible.
  const std::vector<std::string> cohesive = {"contact.ced_j_m3=5e5", "time.flow_time_s=0"};
  auto compacted_keys = cohesive;
  compacted_keys.push_back("fill.compaction=cohesionless");
  const CaseConfig c = small_case(compacted_keys);
  const RunResult loose = settle_only(small_case(cohesive));
  const RunResult dense = settle_only(c);
  const double fill_height = c.apparatus.fill_height_m;
  CHECK(loose.compaction_time_s == -1.0);
  CHECK(dense.compaction_calm);
  CHECK(dense.compaction_time_s >= c.fill.settle_min_time_s);
  CHECK(dense.settled);  // and at rest again under the cohesive laws before the flaps open
  CHECK(dense.settled_bed_height_m < fill_height);
  CHECK(dense.settled_bed_height_m > 0.55 / 0.74 * fill_height);
  CHECK(loose.settled_bed_height_m > 1.25 * fill_height);  // frozen loose: 0.18 m at this CED
  CHECK(dense.mass_initial_kg == Approx(loose.mass_initial_kg).epsilon(1e-12));
  // Deterministic for a case and thread count.
  const RunResult again = settle_only(c);
  CHECK(again.settled_bed_height_m == dense.settled_bed_height_m);
  CHECK(again.compaction_steps == dense.compaction_steps);
}

TEST_CASE("fill compaction: a bad protocol name and a packing file beside it are refused with the key named", "[fill]") {
  CHECK_THROWS_WITH(small_case({"fill.compaction=tamped"}), Catch::Contains("fill.compaction"));
  CHECK_THROWS_WITH(small_case({"fill.compaction=cohesionless", "fill.packing_file=pack.h5"}),
                    Catch::Contains("fill.packing_file"));
  CHECK_THROWS_AS(compaction_requested("tamped"), ConfigError);
}

TEST_CASE("fill compaction: --export-liggghts refuses it and names the packing route", "[fill]") {
  const CaseConfig c = small_case({"fill.compaction=cohesionless"});
  CHECK_THROWS_WITH(io::liggghts_deck_input(c, io::LiggghtsExportOptions{}), Catch::Contains("--save-packing"));
}
