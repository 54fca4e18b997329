// Bad case files: every kind of error names the file, the key (with its line where known) and the allowed
// range, and dem-run exits with the configuration exit code without writing anything.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <sys/wait.h>

#include "solver/case/case_file.hpp"
#include "solver/core/errors.hpp"

using namespace dd;
namespace fs = std::filesystem;

namespace {

std::string small_case_text() {
  std::ifstream in(std::string(DD_SOURCE_DIR) + "/data/cases/small.toml");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto p = s.find(from);
  REQUIRE(p != std::string::npos);
  return s.replace(p, from.size(), to);
}

std::string error_of(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    load_case_text(text, "bad.toml", overrides);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

int line_of(const std::string& text, const std::string& needle) {
  const auto p = text.find(needle);
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(p), '\n'));
}

int run_cli(const std::string& args) {
  const int status = std::system((std::string(DEM_RUN_EXE) + " " + args + " > /dev/null 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

TEST_CASE("the bundled cases are valid", "[case]") {
  for (const char* name : {"small.toml", "paper.toml"}) {
    INFO(name);
    CHECK_NOTHROW(load_case(std::string(DD_SOURCE_DIR) + "/data/cases/" + name));
  }
}

TEST_CASE("case-file errors name file, key, line and range", "[case]") {
  const std::string good = small_case_text();
  REQUIRE(error_of(good).empty());

  SECTION("unknown key") {
    const auto bad = replace(good, "friction_pp = 0.5", "friction_pp = 0.5\nfriction_ppp = 0.4");
    const auto msg = error_of(bad);
    CHECK_THAT(msg, Catch::Contains("bad.toml:" + std::to_string(line_of(bad, "friction_ppp"))));
    CHECK_THAT(msg, Catch::Contains("unknown key 'contact.friction_ppp'"));
  }
  SECTION("missing key") {
    const auto msg = error_of(replace(good, "ced_j_m3 = 0.0", ""));
    CHECK_THAT(msg, Catch::Contains("bad.toml"));
    CHECK_THAT(msg, Catch::Contains("missing required key 'contact.ced_j_m3'"));
    CHECK_THAT(msg, Catch::Contains("[0, 1e+09]"));
  }
  SECTION("wrong type") {
    const auto bad = replace(good, "friction_pp = 0.5", "friction_pp = \"high\"");
    const auto msg = error_of(bad);
    CHECK_THAT(msg, Catch::Contains("bad.toml:" + std::to_string(line_of(bad, "friction_pp"))));
    CHECK_THAT(msg, Catch::Contains("'contact.friction_pp' must be a number"));
  }
  SECTION("out of range") {
    const auto bad = replace(good, "poisson_ratio = 0.3", "poisson_ratio = 0.7");
    const auto msg = error_of(bad);
    CHECK_THAT(msg, Catch::Contains("bad.toml:" + std::to_string(line_of(bad, "poisson_ratio = 0.7"))));
    CHECK_THAT(msg, Catch::Contains("'particles.poisson_ratio'"));
    CHECK_THAT(msg, Catch::Contains("outside [0, 0.5]"));
  }
  SECTION("bad choice") {
    const auto msg = error_of(replace(good, "rolling_model = \"epsd2\"", "rolling_model = \"epsd3\""));
    CHECK_THAT(msg, Catch::Contains("\"epsd3\" is not one of \"none\" \"cdt\" \"epsd\" \"epsd2\""));
  }
  SECTION("syntax error") {
    const auto bad = replace(good, "[walls]", "[walls");
    CHECK_THAT(error_of(bad), Catch::Contains("bad.toml:" + std::to_string(line_of(bad, "[walls")) + ": TOML syntax error"));
  }
  SECTION("relations between keys") {
    CHECK_THAT(error_of(replace(good, "slot_width_m = 0.05", "slot_width_m = 0.2")),
               Catch::Contains("slot_width_m must be smaller than apparatus.upper_width_m"));
  }
  SECTION("overrides are checked like the file") {
    CHECK_THAT(error_of(good, {"contact.friction_pp=-1"}), Catch::Contains("(override): key 'contact.friction_pp'"));
    CHECK_THAT(error_of(good, {"contact.nope=1"}), Catch::Contains("unknown key 'contact.nope'"));
    CHECK_THAT(error_of(good, {"contact.friction_pp"}), Catch::Contains("must have the form key=value"));
    CHECK(load_case_text(good, "ok.toml", {"contact.friction_pp=0.7"}).contact.friction_pp == 0.7);
    CHECK(load_case_text(good, "ok.toml", {"contact.rolling_model=cdt"}).contact.rolling_model == RollingModel::kCdt);
  }
}

TEST_CASE("dem-run: a bad case exits 2 and writes nothing", "[case][cli]") {
  const fs::path dir = fs::path(DD_BINARY_DIR) / "tests" / "solver" / "case_cli";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string bad = (dir / "bad.toml").string();
  std::ofstream(bad) << replace(small_case_text(), "poisson_ratio = 0.3", "poisson_ratio = 0.7");
  const std::string out = (dir / "out.h5").string();
  CHECK(run_cli(bad + " --out " + out) == kExitConfigError);
  CHECK(run_cli(std::string(DD_SOURCE_DIR) + "/data/cases/small.toml --set contact.ced_j_m3=-5 --out " + out) ==
        kExitConfigError);
  CHECK(run_cli((dir / "missing.toml").string() + " --out " + out) == kExitIoError);
  CHECK(!fs::exists(out));
  CHECK(!fs::exists(out + ".part"));
  // The implosion pre-check: CED 7e5 with E = 5e6 Pa gives delta/R* ~ 1.4; refused with the physics exit code.
  CHECK(run_cli(std::string(DD_SOURCE_DIR) +
                "/data/cases/small.toml --set particles.youngs_modulus_pa=5e6 --set contact.ced_j_m3=7e5 --out " + out) ==
        kExitPhysicsError);
  fs::remove_all(dir);
}

TEST_CASE("docs/case-file.md holds the key table that dem-run --print-schema writes", "[case]") {
  std::ifstream f(std::string(DD_SOURCE_DIR) + "/docs/case-file.md");
  REQUIRE(f);
  std::stringstream ss;
  ss << f.rdbuf();
  // Regenerate with: build/dem-run --print-schema, pasted below "## Keys".
  CHECK(ss.str().find(dd::case_schema_markdown()) != std::string::npos);
}
