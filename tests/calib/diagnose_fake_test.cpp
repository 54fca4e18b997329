// The discrepancy loop end to end on the fake solver (FAKE_DEM_MODEL=calib, tests/calib/fake_dem_run.cpp): the real
// dem-sweep and dem-diagnose CLIs on tests/calib/data/diagnose_fake/, in seconds. A hidden candidate is named, null
// data name nothing (consistent), an out-of-family effect names nothing (unexplained), and report.json ranks the
// candidates by their penalised held-out errors. The seeds were fixed before any result was seen: the first three
// seeds that draw each candidate (1, 2, 5: wall adhesion; 3, 4, 7: capillary bridges), and seeds 1-3 for the null
// and out-of-family data. The GP surrogate ([surrogate] kind = "gp") runs on a Latin-hypercube base design
// (base_design_lhs.toml) with the first seed that draws each candidate (1, 3) and null seed 1, and on two merged
// folders with seed 2.
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "tests/calib/test_files.hpp"

using namespace dd::calib;
namespace fs = std::filesystem;

namespace {

const std::string kData = std::string(DD_SOURCE_DIR) + "/tests/calib/data/diagnose_fake";
const char* kOpenings = "0.09,0.12,0.15";
constexpr double kNoiseFloorRel = 0.005;  // noise_floor.mass_rel of the fake diagnosis file

struct Env {
  Env() {
    setenv("FAKE_DEM_MODEL", "calib", 1);
    setenv("FAKE_DEM_NOISE", "0.02", 1);  // 2 % seed scatter on mass loss and flow rate
  }
  ~Env() {
    unsetenv("FAKE_DEM_MODEL");
    unsetenv("FAKE_DEM_NOISE");
  }
};

std::string text(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

int sh(const std::string& cmd, const fs::path& log) {
  return WEXITSTATUS(std::system((cmd + " > " + log.string() + " 2>&1").c_str()));
}

/// The base sweep of `design` (default base_design.toml, 72 runs) on the fake, in `dir`/`name`.
fs::path base_sweep(const fs::path& dir, const std::string& design = kData + "/base_design.toml",
                    const std::string& name = "base") {
  const fs::path b = dir / name;
  const std::string sweep = std::string(DEM_SWEEP);
  REQUIRE(sh(sweep + " plan " + design + " --out " + b.string(), dir / (name + "-plan.log")) == 0);
  const std::string solver = " -P 2 --quiet --solver " + std::string(FAKE_DEM_RUN);
  REQUIRE(sh(sweep + " run " + b.string() + solver, dir / (name + "-sweep.log")) == 0);
  REQUIRE(sh(sweep + " collect " + b.string(), dir / (name + "-collect.log")) == 0);
  return b;
}

/// A fixture of kData with its relative base_case made absolute, `edits` (from -> to) applied, written to `dir`.
std::string edited_fixture(const fs::path& dir, const std::string& file,
                           const std::vector<std::pair<std::string, std::string>>& edits) {
  std::string t = text(kData + "/" + file);
  const std::string rel = "base_case = \"../../../../data/cases/diagnose.toml\"";
  std::vector<std::pair<std::string, std::string>> all{{rel, "base_case = \"" + std::string(DD_SOURCE_DIR) +
                                                                 "/data/cases/diagnose.toml\""}};
  all.insert(all.end(), edits.begin(), edits.end());
  for (const auto& [from, to] : all) {
    const size_t at = t.find(from);
    REQUIRE(at != std::string::npos);
    t.replace(at, from.size(), to);
  }
  return test::write(dir / file, t);
}

/// The fake diagnosis file with the GP surrogate.
std::string gp_config(const fs::path& dir) {
  return edited_fixture(dir, "diagnose.toml", {{"[synth]", "[surrogate]\nkind = \"gp\"\n\n[synth]"}});
}

size_t manifest_runs(const fs::path& sweep) {
  std::istringstream in(text(sweep / "manifest.csv"));
  size_t n = 0;
  for (std::string line; std::getline(in, line);) n += !line.empty();
  return n - 1;  // the header
}

struct CandidateRow {
  std::string name;
  int rank = 0;
  double penalised = 0, confirmed = -1;
};

struct DatumRow {
  std::string label;
  double measured = 0, sigma = 0, sigma_confirm = 0, sim_seed_std = 0, rep_scatter = 0;
};

struct Report {
  std::string hidden;  // truth.toml's candidate
  std::string finding, named, best;
  std::vector<CandidateRow> candidates;  // in report.json's order
  std::vector<DatumRow> data;
  std::string json;
};

std::string field(const std::string& s, const std::string& key) {
  std::smatch m;
  if (std::regex_search(s, m, std::regex("\"" + key + "\": \"?([^\",}]*)\"?"))) return m[1];
  return "";
}

double number(const std::string& s, const std::string& key) {
  const std::string v = field(s, key);
  return v.empty() || v == "null" ? -1 : std::stod(v);
}

/// report.json is written one candidate and one datum per line (diagnose_report.cpp).
Report read_report(const fs::path& out) {
  Report r;
  r.json = text(out / "diag" / "report.json");
  std::smatch m;
  const std::string truth = text(out / "synth" / "truth.toml");
  if (std::regex_search(truth, m, std::regex("candidate = \"([^\"]*)\""))) r.hidden = m[1];
  r.finding = field(r.json, "finding");
  r.named = field(r.json, "named_cause");
  r.best = field(r.json, "best_candidate");
  std::istringstream lines(r.json.substr(r.json.find("\"candidates\"")));
  for (std::string line; std::getline(lines, line);)
    if (line.find("\"rank\"") != std::string::npos)
      r.candidates.push_back({field(line, "name"), static_cast<int>(number(line, "rank")),
                              number(line, "penalised_error"), number(line, "confirmed_error")});
  std::istringstream dl(r.json.substr(r.json.find("\"data\""), r.json.find("\"dropped\"") - r.json.find("\"data\"")));
  for (std::string line; std::getline(dl, line);)
    if (line.find("\"label\"") != std::string::npos)
      r.data.push_back({field(line, "label"), number(line, "measured"), number(line, "sigma"),
                        number(line, "sigma_confirm"), number(line, "sim_seed_std"),
                        number(line, "rep_scatter_pooled")});
  return r;
}

std::string base_args(const std::vector<fs::path>& bases) {
  std::string s;
  for (const auto& b : bases) s += " --base-sweep " + b.string();
  return s;
}

/// `dem-diagnose synth` (flags: "", "--null" or "--out-of-family NAME") and `dem-diagnose run` on its data, with the
/// diagnosis file `cfg` and the base sweep folders `bases`.
Report diagnose_with(const fs::path& dir, const std::vector<fs::path>& bases, const std::string& cfg,
                     const std::string& name, int seed, const std::string& flags) {
  const fs::path out = dir / (name + "-" + std::to_string(seed));
  const std::string exe = std::string(DEM_DIAGNOSE);
  const std::string common = " -P 2 --quiet --solver " + std::string(FAKE_DEM_RUN);
  REQUIRE(sh(exe + " synth " + cfg + " --seed " + std::to_string(seed) + " --openings " + kOpenings + " --out " +
                 (out / "synth").string() + " " + flags + common,
             dir / (name + "-synth.log")) == 0);
  const fs::path run_log = out / "run.log";
  REQUIRE(sh(exe + " run " + cfg + " --measurements " + (out / "synth" / "measured.toml").string() +
                 base_args(bases) + " --out " + (out / "diag").string() + common,
             run_log) == 0);
  Report r = read_report(out);
  INFO(text(run_log));
  // The CLI's summary line carries the same finding and cause.
  CHECK_THAT(text(run_log), Catch::Contains("finding: " + r.finding + "; named cause: " + r.named));
  return r;
}

Report diagnose(const fs::path& dir, const fs::path& base, const std::string& name, int seed,
                const std::string& flags) {
  return diagnose_with(dir, {base}, kData + "/diagnose.toml", name, seed, flags);
}

/// `dem-diagnose run` that must fail with exit 2 (bad input) and a message containing `what`.
void check_refused(const fs::path& dir, const std::string& cfg, const fs::path& measured,
                   const std::vector<fs::path>& bases, const std::string& what) {
  const fs::path log = dir / "refused.log";
  CHECK(sh(std::string(DEM_DIAGNOSE) + " run " + cfg + " --measurements " + measured.string() + base_args(bases) +
               " --out " + (dir / "refused").string() + " --quiet --solver " + FAKE_DEM_RUN,
           log) == 2);
  CHECK_THAT(text(log), Catch::Contains(what));
}

/// The GP surrogate's part of report.json: kind gp, the surrogate's n, and each datum's LOO check over its opening's
/// base runs (`runs_per_opening`) with an RMS standardised error a calibrated emulator gives (near 1).
void check_gp(const Report& r, int runs_per_opening, int seeds_per_node) {
  INFO(r.json);
  CHECK_THAT(r.json,
             Catch::Contains("\"surrogate\": {\"kind\": \"gp\", \"mean\": \"linear\", \"kernel\": \"matern52\""));
  CHECK(number(r.json, "seeds_per_node") == seeds_per_node);
  const std::regex loo("\"surrogate_loo\": \\{\"runs\": (\\d+), \"rms_z\": ([^,]+), \"within_2\": ([^}]+)\\}");
  const size_t from = r.json.find("\"data\""), to = r.json.find("\"dropped\"");
  std::istringstream lines(r.json.substr(from, to - from));
  int n = 0;
  for (std::string line; std::getline(lines, line);) {
    if (line.find("\"label\"") == std::string::npos) continue;
    std::smatch m;
    REQUIRE(std::regex_search(line, m, loo));
    ++n;
    CHECK(std::stoi(m[1]) == runs_per_opening);
    CHECK(std::stod(m[2]) > 0.5);
    CHECK(std::stod(m[2]) < 2.0);
    CHECK(std::stod(m[3]) >= 0.75);
  }
  CHECK(n == static_cast<int>(r.data.size()));
}

/// Checks every report shares: mass loss and flow rate at the three openings (the fake has no angles), sigma from
/// the scatter (above the floor, with a seed scatter and a repetition scatter), and the candidates listed by rank with non-decreasing penalised errors.
void check_common(const Report& r) {
  INFO(r.json);
  REQUIRE(r.data.size() == 6);
  for (const auto& x : r.data) {
    CHECK((x.label.rfind("mass_loss_kg@", 0) == 0 || x.label.rfind("flow_rate_kg_s@", 0) == 0));
    CHECK(x.sim_seed_std > 0);
    CHECK(x.rep_scatter > 0);
    CHECK(x.sigma > kNoiseFloorRel * x.measured * (1 + 1e-6));  // not floored: the scatter sets it
    CHECK(x.sigma_confirm > kNoiseFloorRel * x.measured * (1 + 1e-6));
  }
  REQUIRE(r.candidates.size() == 2);
  for (size_t k = 0; k < r.candidates.size(); ++k) {
    CHECK(r.candidates[k].rank == static_cast<int>(k + 1));
    CHECK(r.candidates[k].confirmed >= 0);  // confirm_top = 2: both confirmed
    if (k > 0) CHECK(r.candidates[k].penalised >= r.candidates[k - 1].penalised);
  }
}

}  // namespace

TEST_CASE("dem-diagnose on the fake solver: a hidden candidate is named, ranked first, on each seed",
          "[diagnose][fake]") {
  Env env;
  const fs::path dir = test::fresh_dir("diagnose_fake", "hidden");
  const fs::path base = base_sweep(dir);
  const std::pair<int, const char*> seeds[] = {{1, "wall_adhesion"},    {2, "wall_adhesion"},
                                               {5, "wall_adhesion"},    {3, "capillary_bridge"},
                                               {4, "capillary_bridge"}, {7, "capillary_bridge"}};
  for (const auto& [seed, expected] : seeds) {
    const Report r = diagnose(dir, base, "hidden", seed, "");
    INFO("seed " << seed << "\n" << r.json);
    REQUIRE(r.hidden == expected);  // the seed draws this candidate (draw_hidden_effect)
    check_common(r);
    CHECK(r.finding == "explained");
    CHECK(r.named == r.hidden);
    CHECK(r.best == r.named);
    CHECK(r.candidates[0].name == r.named);  // the best-scoring (rank 1) is the one tested and named
    CHECK(r.candidates[0].confirmed < r.candidates[1].confirmed);
  }
}

TEST_CASE("dem-diagnose on the fake solver: null data name nothing and are consistent", "[diagnose][fake]") {
  Env env;
  const fs::path dir = test::fresh_dir("diagnose_fake", "null");
  const fs::path base = base_sweep(dir);
  for (int seed : {1, 2, 3}) {
    const Report r = diagnose(dir, base, "null", seed, "--null");
    INFO("seed " << seed << "\n" << r.json);
    REQUIRE(r.hidden == "none");
    check_common(r);
    CHECK(r.named == "none");
    CHECK(r.finding == "consistent");
  }
}

TEST_CASE("dem-diagnose on the fake solver: an out-of-family effect names no candidate and is unexplained",
          "[diagnose][fake]") {
  Env env;
  const fs::path dir = test::fresh_dir("diagnose_fake", "out_of_family");
  const fs::path base = base_sweep(dir);
  for (int seed : {1, 2, 3}) {
    const Report r = diagnose(dir, base, "oof", seed, "--out-of-family wall_friction");
    INFO("seed " << seed << "\n" << r.json);
    REQUIRE(r.hidden == "out_of_family:wall_friction");
    check_common(r);
    CHECK(r.named == "none");
    CHECK(r.finding == "unexplained");
    CHECK_THAT(text(dir / ("oof-" + std::to_string(seed)) / "synth" / "truth.toml"),
               Catch::Contains("[out_of_family]\n\"walls.friction\" = 0.8"));
  }
}

TEST_CASE("dem-diagnose on the fake solver with a GP surrogate over a Latin-hypercube base design: a hidden "
          "candidate is named, null data name nothing, the grid surrogate refuses the design",
          "[diagnose][fake]") {
  Env env;
  const fs::path dir = test::fresh_dir("diagnose_fake", "gp_lhs");
  const fs::path base = base_sweep(dir, kData + "/base_design_lhs.toml");
  REQUIRE(manifest_runs(base) == 72);
  const std::string cfg = gp_config(dir);
  const std::pair<int, const char*> seeds[] = {{1, "wall_adhesion"}, {3, "capillary_bridge"}};
  for (const auto& [seed, expected] : seeds) {
    const Report r = diagnose_with(dir, {base}, cfg, "hidden", seed, "");
    INFO("seed " << seed << "\n" << r.json);
    REQUIRE(r.hidden == expected);
    check_common(r);
    check_gp(r, 24, 2);  // 12 points x 2 seeds per opening
    CHECK(r.finding == "explained");
    CHECK(r.named == r.hidden);
  }
  const Report null = diagnose_with(dir, {base}, cfg, "null", 1, "--null");
  INFO(null.json);
  REQUIRE(null.hidden == "none");
  check_common(null);
  check_gp(null, 24, 2);
  CHECK(null.named == "none");
  CHECK(null.finding == "consistent");
  check_refused(dir, kData + "/diagnose.toml", dir / "null-1" / "synth" / "measured.toml", {base},
                "the base sweep is not a full grid");
}

TEST_CASE("dem-diagnose on the fake solver: two --base-sweep folders merge into one GP base design, a bad "
          "surrogate.log_keys is refused",
          "[diagnose][fake]") {
  Env env;
  const fs::path dir = test::fresh_dir("diagnose_fake", "gp_merge");
  // Two waves of one design, as dem-calibrate writes them: the second has other points and one seed.
  const fs::path w1 = base_sweep(dir, kData + "/base_design_lhs.toml", "wave1");
  const fs::path w2 = base_sweep(
      dir, edited_fixture(dir, "base_design_lhs.toml", {{"seed = 3", "seed = 4"}, {"count = 12", "count = 6"},
                                                        {"values = [1, 2]", "values = [3]"}}),
      "wave2");
  REQUIRE(manifest_runs(w1) == 72);
  REQUIRE(manifest_runs(w2) == 18);
  const std::string cfg = gp_config(dir);
  const Report r = diagnose_with(dir, {w1, w2}, cfg, "merged", 2, "");
  INFO(r.json);
  REQUIRE(r.hidden == "wall_adhesion");
  check_common(r);
  CHECK(number(r.json, "base_runs") == manifest_runs(w1) + manifest_runs(w2));
  CHECK_THAT(r.json, Catch::Contains("\"base_sweeps\": [\"" + w1.string() + "\", \"" + w2.string() + "\"]"));
  check_gp(r, 12 * 2 + 6, 1);  // per opening: 24 runs of wave 1, 6 of wave 2; wave 2's points run once
  CHECK(r.named == r.hidden);
  // The grid surrogate takes one folder.
  check_refused(dir, kData + "/diagnose.toml", dir / "merged-2" / "synth" / "measured.toml", {w1, w2},
                "set [surrogate] kind = \"gp\"");
  // surrogate.log_keys must name keys the design varies (AED is tied to CED here), checked before any run.
  fs::create_directories(dir / "log_keys");
  const std::string log_cfg = edited_fixture(
      dir / "log_keys", "diagnose.toml",
      {{"[synth]", "[surrogate]\nkind = \"gp\"\nlog_keys = [\"walls.aed_j_m3\"]\n\n[synth]"}});
  check_refused(dir, log_cfg, dir / "merged-2" / "synth" / "measured.toml", {w1, w2},
                log_cfg + ": surrogate.log_keys: 'walls.aed_j_m3' is not a key");
}
