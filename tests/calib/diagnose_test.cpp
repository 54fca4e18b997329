// Building blocks of the discrepancy loop: the diagnosis file, the measurement file's repetition scatter and the
// discharge rate from a load-cell series. The loop itself runs end to end on the solver in tests/diagnose.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>

#include "calib/diagnose/diagnose.hpp"
#include "calib/errors.hpp"
#include "calib/sweep/collect.hpp"
#include "calib/sweep/manifest.hpp"
#include "calib/sweep/sampling.hpp"
#include "calib/table/measurements.hpp"
#include "calib/table/results_table.hpp"
#include "tests/calib/test_files.hpp"

using namespace dd::calib;
namespace fs = std::filesystem;

namespace {

fs::path fresh(const std::string& name) { return test::fresh_dir("diagnose", name); }
using test::write;

std::string text_of(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("discharge rate: a linear discharge gives its slope, start-up and tail excluded", "[diagnose]") {
  // Flap opens at 0.1 s; 1 s of constant 0.5 kg/s, then rest. Samples every 10 ms.
  std::vector<double> t, m;
  for (int i = 0; i <= 200; ++i) {
    const double ti = 0.01 * i;
    t.push_back(ti);
    m.push_back(2.0 - 0.5 * std::clamp(ti - 0.1, 0.0, 1.0));
  }
  CHECK(discharge_rate_kg_s(t, m, 0.1) == Approx(0.5).epsilon(1e-9));
  // A quadratic (accelerating) start changes the answer only through the 20-80 % window: rate = 0.6 L / (t80 - t20).
  std::vector<double> mq;
  for (double ti : t) mq.push_back(2.0 - 0.5 * std::pow(std::clamp(ti - 0.1, 0.0, 1.0), 2));
  const double expected = 0.6 * 0.5 / (std::sqrt(0.8) - std::sqrt(0.2));
  CHECK(discharge_rate_kg_s(t, mq, 0.1) == Approx(expected).epsilon(2e-3));  // sampling error of the crossings
}

TEST_CASE("discharge rate: no flow, too few samples and mismatched series give NaN", "[diagnose]") {
  CHECK(std::isnan(discharge_rate_kg_s({0, 1, 2}, {1, 1, 1}, 0)));
  CHECK(std::isnan(discharge_rate_kg_s({0}, {1}, 0)));
  CHECK(std::isnan(discharge_rate_kg_s({0, 1}, {1}, 0)));
  CHECK(std::isnan(discharge_rate_kg_s({0, 1, 2}, {2, 1, 0}, 5)));  // opens after the last sample
}

TEST_CASE("measurement file: rep_std and reps are read, a negative scatter names the key", "[diagnose]") {
  const fs::path d = fresh("meas");
  const auto ok = write(d / "m.toml", "[[opening]]\nslot_width_m = 0.05\n"
                                      "mass_loss_kg = { mean = 0.3, rep_std = 0.01, reps = 4 }\n"
                                      "aor_deg = { mean = 30 }\nflow_rate_kg_s = { mean = 0.8, rep_std = 0.05 }\n");
  const Measurements m = read_measurements(ok);
  REQUIRE(m.openings.size() == 1);
  REQUIRE(m.openings[0].targets.size() == 3);
  CHECK(m.openings[0].targets[0].rep_std == Approx(0.01));
  CHECK(m.openings[0].targets[0].reps == 4);
  CHECK(std::isnan(m.openings[0].targets[1].rep_std));
  CHECK(m.openings[0].targets[2].observable == Observable::flow_rate);
  CHECK(m.openings[0].targets[2].reps == 3);  // default: the paper's three repetitions
  const auto bad = write(d / "bad.toml", "[[opening]]\nslot_width_m = 0.05\nmass_loss_kg = { mean = 0.3, rep_std = -1 }\n");
  CHECK_THAT(error_of([&] { read_measurements(bad); }), Catch::Contains("opening[0].mass_loss_kg.rep_std"));
}

TEST_CASE("measurement file: the mid rig's keeps mass loss, widens the AOR band and drops the shear angle", "[diagnose]") {
  const Measurements m = read_measurements(std::string(DD_SOURCE_DIR) + "/data/paper/measurements_mid_rig.toml");
  REQUIRE(m.openings.size() == 3);
  CHECK(m.openings[0].arched);
  for (size_t o = 1; o < 3; ++o)
    for (const auto& t : m.openings[o].targets) {
      if (t.observable == Observable::shear_angle) CHECK_FALSE(t.use);
      if (t.observable == Observable::mass_loss) CHECK(t.half_width == Approx(0.1 * t.mean));
      if (t.observable == Observable::aor) {  // 3 sqrt((0.1 mean / 3)^2 + 4^2): the 10 % band plus a 4 deg sd
        CHECK(t.use);
        CHECK(t.half_width == Approx(3 * std::sqrt(std::pow(0.1 * t.mean / 3, 2) + 16)).margin(0.05));
      }
    }
}

TEST_CASE("diagnosis file: the shipped one parses with its four candidates", "[diagnose]") {
  const DiagnoseConfig c = read_diagnose_config(std::string(DD_SOURCE_DIR) + "/data/diagnose/diagnose.toml");
  REQUIRE(c.candidates.size() == 4);
  CHECK(c.candidates[0].name == "wall_adhesion");
  CHECK(c.candidates[0].base == "=contact.ced_j_m3");
  CHECK(c.candidates[1].on.at("contact.capillary_model") == "willett");
  CHECK(c.candidates[3].name == "consolidation_cohesion");
  CHECK(c.candidates[3].key == "contact.consolidation_coefficient");
  CHECK(c.candidates[3].on.at("contact.cohesion_model") == "sjkr_consolidation");
  const DiagnoseConfig paper =
      read_diagnose_config(std::string(DD_SOURCE_DIR) + "/data/diagnose/paper_diagnose.toml");
  REQUIRE(paper.candidates.size() == 4);
  CHECK(paper.candidates[3].name == "consolidation_cohesion");
  // The mid rig's file: a GP over a calibration's runs, in which AED is a base parameter (no wall-adhesion candidate).
  const DiagnoseConfig mid =
      read_diagnose_config(std::string(DD_SOURCE_DIR) + "/data/diagnose/paper_mid_diagnose.toml");
  CHECK(mid.surrogate.kind == SurrogateKind::gp);
  CHECK(mid.surrogate.log_keys == std::vector<std::string>{"contact.ced_j_m3", "walls.aed_j_m3"});
  REQUIRE(mid.candidates.size() == 3);
  for (const auto& k : mid.candidates) CHECK(k.key != "walls.aed_j_m3");
  CHECK(c.noise_seeds.size() >= 2);
  for (const auto& k : c.candidates) CHECK(k.synth_hi >= k.synth_lo);
  CHECK(c.truth.count("contact.ced_j_m3") == 1);
  CHECK(c.angle_delta == AngleDelta::mean);
  CHECK(std::string(to_string(c.angle_delta)) == "mean");
  CHECK(c.confirm_own_scatter);
  CHECK(c.confirm_top == 2);
  CHECK(c.min_rel_gain_surrogate == 0);
}

TEST_CASE("diagnosis file: bad input names the file, the key and the allowed values", "[diagnose]") {
  const fs::path d = fresh("config");
  write(d / "case.toml", "# not read by the parser\n");
  const std::string cand = "\n[[candidate]]\nname = \"x\"\nkey = \"contact.y\"\nlevels = [1]\n";
  const auto unknown = write(d / "unknown.toml", "base_case = \"case.toml\"\nnoise_seeds = [1, 2]\n" + cand);
  const std::string e1 = error_of([&] { read_diagnose_config(unknown); });
  CHECK_THAT(e1, Catch::Contains("unknown.toml") && Catch::Contains("line 2") && Catch::Contains("noise_seeds") &&
                     Catch::Contains("allowed"));
  const auto missing = write(d / "missing.toml", "base_case = \"nope.toml\"\n" + cand);
  CHECK_THAT(error_of([&] { read_diagnose_config(missing); }), Catch::Contains("does not exist"));
  const auto range = write(d / "range.toml", "base_case = \"case.toml\"\n[decision]\nmin_rel_gain = 2\n" + cand);
  CHECK_THAT(error_of([&] { read_diagnose_config(range); }), Catch::Contains("decision.min_rel_gain") &&
                                                                 Catch::Contains("outside [0, 1]"));
  const auto sur = write(d / "sur.toml", "base_case = \"case.toml\"\n[decision]\nmin_abs_gain_surrogate = -1\n" + cand);
  CHECK_THAT(error_of([&] { read_diagnose_config(sur); }), Catch::Contains("decision.min_abs_gain_surrogate") &&
                                                               Catch::Contains("outside [0,"));
  const auto seeds = write(d / "seeds.toml", "base_case = \"case.toml\"\n[seeds]\nnoise = [1, 2]\ndelta = [3]\n" + cand);
  CHECK_THAT(error_of([&] { read_diagnose_config(seeds); }), Catch::Contains("subset"));
  const auto nolevels = write(d / "nolevels.toml", "base_case = \"case.toml\"\n[[candidate]]\nname = \"x\"\nkey = \"k\"\n");
  CHECK_THAT(error_of([&] { read_diagnose_config(nolevels); }), Catch::Contains("candidate[0].levels"));
  const auto beyond = write(d / "beyond.toml", "base_case = \"case.toml\"\n[[candidate]]\nname = \"x\"\nkey = \"k\"\n"
                                                 "levels = [0.3, 0.6]\nsynth_range = [0.6, 0.9]\n");
  CHECK_THAT(error_of([&] { read_diagnose_config(beyond); }),
             Catch::Contains("beyond.toml") && Catch::Contains("line 6") &&
                 Catch::Contains("candidate[0].synth_range") && Catch::Contains("largest level 0.6") &&
                 Catch::Contains("hi <= max(levels)"));
  const auto pool = write(d / "pool.toml", "base_case = \"case.toml\"\n[delta]\nangles = \"median\"\n" + cand);
  CHECK_THAT(error_of([&] { read_diagnose_config(pool); }), Catch::Contains("pool.toml") && Catch::Contains("line 3") &&
                                                                Catch::Contains("per_opening, mean, linear"));
  const auto sc = write(d / "sc.toml", "base_case = \"case.toml\"\n[decision]\nconfirm_scatter = \"own\"\n" + cand);
  CHECK_THAT(error_of([&] { read_diagnose_config(sc); }), Catch::Contains("sc.toml") && Catch::Contains("line 3") &&
                                                              Catch::Contains("\"base_optimum\" or \"own_runs\""));
  const auto top = write(d / "top.toml", "base_case = \"case.toml\"\n[decision]\nconfirm_top = 1.5\n" + cand);
  CHECK_THAT(error_of([&] { read_diagnose_config(top); }), Catch::Contains("decision.confirm_top must be a whole"));
  const auto top0 = write(d / "top0.toml", "base_case = \"case.toml\"\n[decision]\nconfirm_top = 0\n" + cand);
  CHECK_THAT(error_of([&] { read_diagnose_config(top0); }), Catch::Contains("decision.confirm_top") &&
                                                                Catch::Contains("outside [1, 10]"));
  const auto rs = write(d / "rs.toml", "base_case = \"case.toml\"\n[decision]\nmin_rel_gain_surrogate = 1.2\n" + cand);
  CHECK_THAT(error_of([&] { read_diagnose_config(rs); }), Catch::Contains("decision.min_rel_gain_surrogate") &&
                                                              Catch::Contains("outside [0, 1]"));
  const auto dflt = write(d / "dflt.toml", "base_case = \"case.toml\"\n[decision]\nmin_rel_gain = 0.4\n" + cand);
  const DiagnoseConfig dc = read_diagnose_config(dflt);
  CHECK(dc.min_rel_gain_surrogate == Approx(0.4));  // defaults to min_rel_gain
  CHECK_FALSE(dc.confirm_own_scatter);
  CHECK(dc.confirm_top == 1);
  const auto none = write(d / "none.toml", "base_case = \"case.toml\"\n");
  CHECK_THAT(error_of([&] { read_diagnose_config(none); }), Catch::Contains("no [[candidate]]"));
}

TEST_CASE("synthetic data: only candidates with a synth_range are drawn, strengths stay in range", "[diagnose]") {
  const DiagnoseConfig c = read_diagnose_config(std::string(DD_SOURCE_DIR) + "/data/diagnose/diagnose.toml");
  std::map<std::string, int> drawn;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    const SynthResult r = draw_hidden_effect(c, seed);
    const Candidate* cand = nullptr;
    for (const auto& k : c.candidates)
      if (k.name == r.candidate) cand = &k;
    REQUIRE(cand != nullptr);
    CHECK(cand->synth_hi > 0);
    CHECK(r.strength >= cand->synth_lo * (1 - 1e-3));
    CHECK(r.strength <= cand->synth_hi * (1 + 1e-3));
    CHECK(draw_hidden_effect(c, seed).strength == r.strength);  // the seed decides
    ++drawn[r.candidate];
  }
  CHECK(drawn.count("rolling_cohesion") == 0);  // shipped without a synth_range: a rival only
  CHECK(drawn.count("consolidation_cohesion") == 0);  // likewise
  CHECK(drawn["wall_adhesion"] > 60);
  CHECK(drawn["capillary_bridge"] > 60);
  DiagnoseConfig none = c;
  for (auto& k : none.candidates) k.synth_lo = k.synth_hi = 0;
  CHECK_THAT(error_of([&] { draw_hidden_effect(none, 1); }), Catch::Contains("no candidate has a synth_range"));
}

TEST_CASE("angle deltas pooled over the openings: mean and line in the slot width, other observables untouched",
          "[diagnose]") {
  // AOR at three openings (one without a value), mass loss at two, shear at one.
  std::vector<Datum> data;
  auto add = [&](double slot, Observable o) {
    Datum x;
    x.slot_width_m = slot;
    x.observable = o;
    data.push_back(x);
  };
  add(0.05, Observable::aor);
  add(0.06, Observable::aor);
  add(0.07, Observable::aor);
  add(0.08, Observable::aor);
  add(0.05, Observable::mass_loss);
  add(0.06, Observable::mass_loss);
  add(0.07, Observable::shear_angle);
  const std::vector<bool> has{true, true, true, false, true, true, true};
  const std::vector<double> delta0{2, 7, 6, 0, -0.1, -0.2, 4};
  std::vector<double> d = delta0;
  pool_angle_delta(data, AngleDelta::per_opening, has, d);
  CHECK(d == delta0);
  d = delta0;
  pool_angle_delta(data, AngleDelta::mean, has, d);
  for (int i = 0; i < 3; ++i) CHECK(d[i] == Approx(5.0));
  CHECK(d[3] == 0);  // no value there: no information, left alone
  CHECK(d[4] == -0.1);
  CHECK(d[5] == -0.2);
  CHECK(d[6] == 4);  // one opening only
  d = delta0;
  pool_angle_delta(data, AngleDelta::linear, has, d);
  // Least squares through (0.05, 2), (0.06, 7), (0.07, 6): slope 200 per m, mean 5 at 0.06.
  CHECK(d[0] == Approx(3.0));
  CHECK(d[1] == Approx(5.0));
  CHECK(d[2] == Approx(7.0));
  CHECK(d[3] == 0);
  // A delta that is already a line is kept exactly.
  std::vector<double> line{1, 2, 3, 0, 0, 0, 0};
  pool_angle_delta(data, AngleDelta::linear, has, line);
  CHECK(line[0] == Approx(1.0));
  CHECK(line[2] == Approx(3.0));
}

namespace {
dd::calib::CandidateResult candidate(const char* name, double penalised, double confirmed) {
  dd::calib::CandidateResult c;
  c.candidate.name = name;
  c.penalised_error = penalised;
  c.confirmed_error = confirmed;
  return c;
}
}  // namespace

TEST_CASE("decision rule: a cause is named only when the base misfits and both cuts pass, thresholds inclusive",
          "[diagnose]") {
  using namespace dd::calib;
  DiagnoseConfig cfg;  // base >= 1.5; cut >= 30 % and >= 1 unit, confirmed and in the surrogate
  // Base 4 (surrogate) and 4 (confirmed); the candidate's 2 and 2 are cuts of 50 % and 2 units.
  Verdict v = decide_cause(candidate("wall_adhesion", 2.0, 2.0), 4.0, 4.0, cfg);
  CHECK(v.named_cause == "wall_adhesion");
  CHECK(v.gain_pct == Approx(50.0));
  CHECK_THAT(v.text, Catch::Contains("a cut of 50 %"));
  // The base within the noise: nothing is named, whatever the candidate does.
  v = decide_cause(candidate("wall_adhesion", 0.1, 0.1), 1.4, 1.4, cfg);
  CHECK(v.named_cause == "none");
  CHECK_THAT(v.text, Catch::Contains("within the noise"));
  // The surrogate cut too small (2.9 of 4 is 27.5 %).
  v = decide_cause(candidate("capillary_bridge", 2.9, 1.0), 4.0, 4.0, cfg);
  CHECK(v.named_cause == "none");
  CHECK_THAT(v.text, Catch::Contains("no candidate lowers"));
  // The confirmation runs do not show it (3.5 of 4 confirmed).
  v = decide_cause(candidate("capillary_bridge", 2.0, 3.5), 4.0, 4.0, cfg);
  CHECK(v.named_cause == "none");
  CHECK_THAT(v.text, Catch::Contains("not confirmed"));
  // A relative cut without the absolute one: 1.5 -> 0.9 is 40 % but 0.6 units.
  v = decide_cause(candidate("capillary_bridge", 0.9, 0.9), 1.5, 1.5, cfg);
  CHECK(v.named_cause == "none");
  // Exactly at every threshold: base 2.0, cuts of 1.0 unit = 50 % (abs binding), named.
  v = decide_cause(candidate("rolling_cohesion", 1.0, 1.0), 2.0, 2.0, cfg);
  CHECK(v.named_cause == "rolling_cohesion");
  cfg.min_abs_gain = 1.01;  // and just above it: not named
  CHECK(decide_cause(candidate("rolling_cohesion", 1.0, 1.0), 2.0, 2.0, cfg).named_cause == "none");
}

TEST_CASE("decision rule: the tested candidate is the lowest confirmed among those with a surrogate cut",
          "[diagnose]") {
  using namespace dd::calib;
  DiagnoseConfig cfg;
  const std::vector<CandidateResult> cands{candidate("a", 3.5, 1.0),   // no surrogate cut (base 4)
                                           candidate("b", 2.0, 2.5),   // cut, confirmed 2.5
                                           candidate("c", 2.5, 1.8)};  // cut, confirmed 1.8
  CHECK(candidate_to_test(cands, {0, 1, 2}, 4.0, cfg) == 2);
  CHECK(candidate_to_test(cands, {1, 0}, 4.0, cfg) == 1);  // c not confirmed: b
  CHECK(candidate_to_test(cands, {0}, 4.0, cfg) == 0);     // none shows the cut: the first-ranked
  CHECK(surrogate_cut(cands[1], 4.0, cfg));
  CHECK_FALSE(surrogate_cut(cands[0], 4.0, cfg));
}

TEST_CASE("decision rule: the finding is explained, unexplained or consistent, split at min_base_error",
          "[diagnose]") {
  using namespace dd::calib;
  DiagnoseConfig cfg;  // min_base_error 1.5
  CHECK(std::string(to_string(Finding::explained)) == "explained");
  CHECK(std::string(to_string(Finding::unexplained)) == "unexplained");
  CHECK(std::string(to_string(Finding::consistent)) == "consistent");
  // A cut at every threshold: explained, and named.
  Verdict v = decide_cause(candidate("wall_adhesion", 1.0, 1.0), 2.0, 2.0, cfg);
  CHECK(v.finding == Finding::explained);
  CHECK(v.named_cause == "wall_adhesion");
  // The base exactly at min_base_error with no candidate cut: a misfit nothing explains.
  v = decide_cause(candidate("wall_adhesion", 1.5, 1.5), 1.5, 1.5, cfg);
  CHECK(v.finding == Finding::unexplained);
  CHECK(v.named_cause == "none");
  CHECK_THAT(v.text, Catch::Contains("unexplained misfit"));
  // Just below it: within the noise, whatever the candidate does.
  v = decide_cause(candidate("wall_adhesion", 0.1, 0.1), 1.49, 1.49, cfg);
  CHECK(v.finding == Finding::consistent);
  CHECK(v.named_cause == "none");
  CHECK_THAT(v.text, Catch::Contains("within the noise"));
  // Above it, each cut missing in turn: unexplained (surrogate 2.9 of 4 is 27.5 %; confirmed 3.5 of 4 is 12.5 %).
  CHECK(decide_cause(candidate("c", 2.9, 1.0), 4.0, 4.0, cfg).finding == Finding::unexplained);
  CHECK(decide_cause(candidate("c", 2.0, 3.5), 4.0, 4.0, cfg).finding == Finding::unexplained);
  // A confirmed cut just short of the absolute threshold (0.99 units) at a base of 1.6: unexplained, not named.
  v = decide_cause(candidate("c", 0.61, 0.61), 1.6, 1.6, cfg);
  CHECK(v.finding == Finding::unexplained);
  CHECK(v.named_cause == "none");
  // The split follows the threshold it is given.
  cfg.min_base_error = 4.5;
  CHECK(decide_cause(candidate("c", 2.0, 2.0), 4.0, 4.0, cfg).finding == Finding::consistent);
  // No confirmed base error (NaN): no misfit shown.
  CHECK(decide_cause(candidate("c", 2.0, 2.0), 4.0, std::nan(""), cfg).finding == Finding::consistent);
}

TEST_CASE("diagnosis file: [[out_of_family]] entries parse, and bad ones name the file, the key and the rule",
          "[diagnose]") {
  const DiagnoseConfig shipped = read_diagnose_config(std::string(DD_SOURCE_DIR) + "/data/diagnose/diagnose.toml");
  REQUIRE(shipped.out_of_family.size() == 2);
  CHECK(find_out_of_family(shipped, "wall_friction").set.at("walls.friction") == "0.8");
  CHECK(find_out_of_family(shipped, "cdt_rolling").set.at("contact.rolling_model") == "cdt");
  const fs::path d = fresh("out_of_family");
  write(d / "case.toml", "# not read by the parser\n");
  const std::string head = "base_case = \"case.toml\"\n[[candidate]]\nname = \"wall_adhesion\"\nkey = \"walls.aed_j_m3\"\n"
                           "levels = [1]\non = { \"contact.x_model\" = \"on\" }\n";
  const std::string truth = "[synth]\ntruth = { \"contact.ced_j_m3\" = 1e5 }\n";
  const auto ok = write(d / "ok.toml", head + "[[out_of_family]]\nname = \"wf\"\ndescription = \"walls\"\n"
                                              "set = { \"walls.friction\" = 0.8, \"contact.rolling_model\" = \"cdt\" }\n" +
                                              truth);
  const DiagnoseConfig c = read_diagnose_config(ok);
  REQUIRE(c.out_of_family.size() == 1);
  CHECK(c.out_of_family[0].description == "walls");
  CHECK(c.out_of_family[0].set.at("contact.rolling_model") == "cdt");
  CHECK_THAT(error_of([&] { find_out_of_family(c, "nope"); }),
             Catch::Contains("ok.toml") && Catch::Contains("'nope'") && Catch::Contains("allowed: wf"));
  CHECK_THAT(error_of([&] { find_out_of_family(read_diagnose_config(write(d / "no.toml", head)), "wf"); }),
             Catch::Contains("no [[out_of_family]] table"));
  auto err = [&](const std::string& name, const std::string& entry, const std::string& tail = "") {
    return error_of([&] { read_diagnose_config(write(d / name, head + "[[out_of_family]]\n" + entry + tail)); });
  };
  CHECK_THAT(err("noname.toml", "set = { \"walls.friction\" = 0.8 }\n"),
             Catch::Contains("noname.toml") && Catch::Contains("line 7") && Catch::Contains("out_of_family[0] needs a name"));
  CHECK_THAT(err("noset.toml", "name = \"wf\"\n"), Catch::Contains("out_of_family[0].set must name at least one"));
  CHECK_THAT(err("clash.toml", "name = \"wall_adhesion\"\nset = { \"walls.friction\" = 0.8 }\n"),
             Catch::Contains("name 'wall_adhesion' is already"));
  CHECK_THAT(err("key.toml", "name = \"wf\"\nset = { \"walls.aed_j_m3\" = 5e5 }\n"),
             Catch::Contains("key.toml") && Catch::Contains("out_of_family[0].set: 'walls.aed_j_m3'") &&
                 Catch::Contains("candidate wall_adhesion") && Catch::Contains("allowed: keys no candidate varies"));
  CHECK_THAT(err("on.toml", "name = \"wf\"\nset = { \"contact.x_model\" = \"off\" }\n"),
             Catch::Contains("'contact.x_model' is a key of candidate wall_adhesion"));
  CHECK_THAT(err("truth.toml", "name = \"wf\"\nset = { \"contact.ced_j_m3\" = 2e5 }\n", truth),
             Catch::Contains("'contact.ced_j_m3' is a key of [synth] truth") &&
                 Catch::Contains("allowed: keys outside the base model"));
  CHECK_THAT(err("unknown.toml", "name = \"wf\"\nvalue = 1\n"),
             Catch::Contains("unknown key 'out_of_family[0].value'") && Catch::Contains("allowed: description, name, set"));
  CHECK_THAT(err("table.toml", "name = \"wf\"\nset = 0.8\n"), Catch::Contains("out_of_family[0].set must be a table"));
  CHECK_THAT(error_of([&] { read_diagnose_config(write(d / "arr.toml", "out_of_family = 3\n" + head)); }),
             Catch::Contains("arr.toml") && Catch::Contains("line 1") && Catch::Contains("array of tables"));
}

TEST_CASE("diagnosis file: decision.confirm_sigma is noise or with_fit and the fake-solver file parses", "[diagnose]") {
  const fs::path d = fresh("confirm_sigma");
  write(d / "case.toml", "# not read by the parser\n");
  const std::string cand = "\n[[candidate]]\nname = \"x\"\nkey = \"contact.y\"\nlevels = [1]\n";
  CHECK_FALSE(read_diagnose_config(write(d / "dflt.toml", "base_case = \"case.toml\"\n" + cand)).confirm_sigma_with_fit);
  CHECK(read_diagnose_config(write(d / "fit.toml", "base_case = \"case.toml\"\n[decision]\nconfirm_sigma = \"with_fit\"\n" +
                                                       cand))
            .confirm_sigma_with_fit);
  const auto bad = write(d / "bad.toml", "base_case = \"case.toml\"\n[decision]\nconfirm_sigma = \"fit\"\n" + cand);
  CHECK_THAT(error_of([&] { read_diagnose_config(bad); }), Catch::Contains("bad.toml") && Catch::Contains("line 3") &&
                                                               Catch::Contains("\"noise\" or \"with_fit\""));
  const DiagnoseConfig fake =
      read_diagnose_config(std::string(DD_SOURCE_DIR) + "/tests/calib/data/diagnose_fake/diagnose.toml");
  CHECK(fake.confirm_sigma_with_fit);
  REQUIRE(fake.candidates.size() == 2);
  CHECK(fake.out_of_family.at(0).name == "wall_friction");
  CHECK_FALSE(read_diagnose_config(std::string(DD_SOURCE_DIR) + "/data/diagnose/diagnose.toml").confirm_sigma_with_fit);
}

TEST_CASE("diagnosis file: [surrogate] is grid by default, gp with its mean and kernel, bad words name the key",
          "[diagnose]") {
  const fs::path d = fresh("surrogate_config");
  write(d / "case.toml", "# not read by the parser\n");
  const std::string head = "base_case = \"case.toml\"\n";
  const std::string cand = "\n[[candidate]]\nname = \"x\"\nkey = \"contact.y\"\nlevels = [1]\n";
  const DiagnoseConfig dflt = read_diagnose_config(write(d / "dflt.toml", head + cand));
  CHECK(dflt.surrogate.kind == SurrogateKind::grid);
  for (const char* f : {"diagnose.toml", "diagnose_ci.toml", "paper_diagnose.toml"})  // the shipped files keep grid
    CHECK(read_diagnose_config(std::string(DD_SOURCE_DIR) + "/data/diagnose/" + f).surrogate.kind ==
          SurrogateKind::grid);
  const DiagnoseConfig gp = read_diagnose_config(write(d / "gp.toml", head + "[surrogate]\nkind = \"gp\"\n" + cand));
  CHECK(gp.surrogate.kind == SurrogateKind::gp);
  CHECK(gp.surrogate.mean == GpMean::linear);
  CHECK(gp.surrogate.kernel == GpKernel::matern52);
  const DiagnoseConfig gp2 = read_diagnose_config(
      write(d / "gp2.toml", head + "[surrogate]\nkind = \"gp\"\nmean = \"constant\"\nkernel = \"sqexp\"\n" + cand));
  CHECK(gp2.surrogate.mean == GpMean::constant);
  CHECK(gp2.surrogate.kernel == GpKernel::sqexp);
  CHECK(gp2.surrogate.log_keys.empty());
  const std::string logs = "[surrogate]\nkind = \"gp\"\nlog_keys = [\"contact.ced_j_m3\", \"walls.aed_j_m3\"]\n";
  const DiagnoseConfig lg = read_diagnose_config(write(d / "log.toml", head + logs + cand));
  CHECK(lg.surrogate.log_keys == std::vector<std::string>{"contact.ced_j_m3", "walls.aed_j_m3"});
  auto err = [&](const std::string& name, const std::string& table) {
    return error_of([&] { read_diagnose_config(write(d / name, head + "[surrogate]\n" + table + cand)); });
  };
  CHECK_THAT(err("kind.toml", "kind = \"kriging\"\n"), Catch::Contains("kind.toml") && Catch::Contains("line 3") &&
                                                          Catch::Contains("surrogate.kind = \"kriging\"") &&
                                                          Catch::Contains("allowed: grid, gp"));
  CHECK_THAT(err("mean.toml", "kind = \"gp\"\nmean = \"quadratic\"\n"),
             Catch::Contains("line 4") && Catch::Contains("surrogate.mean") &&
                 Catch::Contains("allowed: linear, constant"));
  CHECK_THAT(err("kernel.toml", "kind = \"gp\"\nkernel = 3\n"), Catch::Contains("surrogate.kernel must be a string"));
  CHECK_THAT(err("gridmean.toml", "mean = \"linear\"\n"),
             Catch::Contains("surrogate.mean applies to kind = \"gp\" only"));
  CHECK_THAT(err("unknown.toml", "kind = \"gp\"\nnugget = 0.1\n"),
             Catch::Contains("unknown key 'surrogate.nugget'") &&
                 Catch::Contains("allowed: kernel, kind, log_keys, mean"));
  CHECK_THAT(err("gridlog.toml", "log_keys = [\"contact.ced_j_m3\"]\n"),
             Catch::Contains("gridlog.toml") && Catch::Contains("line 3") &&
                 Catch::Contains("surrogate.log_keys applies to kind = \"gp\" only"));
  CHECK_THAT(err("logstr.toml", "kind = \"gp\"\nlog_keys = \"contact.ced_j_m3\"\n"),
             Catch::Contains("line 4") && Catch::Contains("surrogate.log_keys must be an array"));
  CHECK_THAT(err("lognum.toml", "kind = \"gp\"\nlog_keys = [3]\n"),
             Catch::Contains("surrogate.log_keys must be an array of strings"));
  CHECK_THAT(err("logtwice.toml", "kind = \"gp\"\nlog_keys = [\"contact.ced_j_m3\", \"contact.ced_j_m3\"]\n"),
             Catch::Contains("surrogate.log_keys names 'contact.ced_j_m3' twice"));
}

namespace {

const char* kMuR = "contact.rolling_friction";
const char* kCed = "contact.ced_j_m3";

/// A run of the hand-written sweeps below: mu_r, CED (AED tied to it, wall friction fixed), opening, seed (< 0:
/// none, as dem-calibrate's runs that are not replicates).
Assignment run_at(double mu_r, double ced, double slot, int seed = -1) {
  Assignment a{{kMuR, value_text(mu_r)}, {kCed, value_text(ced)}, {"walls.aed_j_m3", value_text(ced)},
               {"walls.friction", "0.41"}, {"apparatus.slot_width_m", value_text(slot)}};
  if (seed >= 0) a["run.seed"] = std::to_string(seed);
  return a;
}

/// The plane every hand-written run's mass loss follows, kg.
double plane(double mu_r, double ced) { return 2 + 3 * mu_r - 4e-6 * ced; }

/// A response exactly linear in mu_r and log10 CED, kg (1.3-3.8 kg over mu_r [0.1, 0.6] x CED [1e5, 2e6]).
double log_plane(double mu_r, double ced) { return 6 + 3 * mu_r - 0.8 * std::log10(ced); }

/// A dem-sweep folder (manifest.csv, results.csv) of `runs`, each ok with the mass loss `response(mu_r, ced)`.
std::string sweep_folder(const fs::path& dir, const std::vector<Assignment>& runs,
                         double (*response)(double, double) = plane) {
  std::vector<PlannedRun> planned;
  std::vector<RunRecord> recs;
  for (const auto& a : runs) {
    planned.push_back({run_id_of(a), a});
    RunRecord r;
    r.run_id = planned.back().run_id;
    r.status = RunStatus::ok;
    r.slot_width_m = std::stod(a.at("apparatus.slot_width_m"));
    r.mass_loss_kg = response(std::stod(a.at(kMuR)), std::stod(a.at(kCed)));
    recs.push_back(r);
  }
  plan_rows((dir / "case.toml").string(), planned, dir.string(), "test");
  write_results_csv((dir / "results.csv").string(), recs);
  return dir.string();
}

/// Latin-hypercube points over mu_r [0.1, 0.6] x CED [0, 4e5].
std::vector<std::pair<double, double>> scattered(int n, std::uint64_t seed) {
  std::vector<std::pair<double, double>> p;
  for (const auto& u : latin_hypercube(n, 2, seed)) p.emplace_back(0.1 + 0.5 * u[0], 4e5 * u[1]);
  return p;
}

/// Latin-hypercube points over mu_r [0.1, 0.6] x CED [1e5, 2e6], CED uniform in log10 (as a calibration samples).
std::vector<std::pair<double, double>> scattered_log(int n, std::uint64_t seed) {
  std::vector<std::pair<double, double>> p;
  for (const auto& u : latin_hypercube(n, 2, seed)) p.emplace_back(0.1 + 0.5 * u[0], 1e5 * std::pow(20.0, u[1]));
  return p;
}

/// Probe points (mu_r, CED) plus the four corners of the design's box (axes: CED, mu_r).
std::vector<std::pair<double, double>> with_corners(std::vector<std::pair<double, double>> probes, const BaseSweep& b) {
  for (double m : {b.axes[1].front(), b.axes[1].back()})
    for (double c : {b.axes[0].front(), b.axes[0].back()}) probes.emplace_back(m, c);
  return probes;
}

/// The largest |surface - response| over the probes.
double largest_error(const DatumSurface& g, const std::vector<std::pair<double, double>>& probes,
                     double (*response)(double, double)) {
  double e = 0;
  for (const auto& [m, c] : probes) e = std::max(e, std::abs(g.eval({c, m}) - response(m, c)));
  return e;
}

}  // namespace

TEST_CASE("GP base surrogate: a linear-mean GP reproduces an exactly linear response over a scattered design",
          "[diagnose]") {
  // Closed form: with a linear mean the GLS trend of data on a plane is the plane itself, the residuals are zero,
  // and the GP mean is the plane everywhere, up to rounding (the tolerance: 1e-8 kg on values of 0.7-3.8 kg). A
  // constant-mean GP only approximates the plane between the runs: the tolerance tells the two apart.
  const fs::path d = fresh("gp_plane");
  std::vector<Assignment> runs;
  for (const auto& [m, c] : scattered(14, 5)) runs.push_back(run_at(m, c, 0.1));
  const BaseSweep b = read_base_sweep({sweep_folder(d, runs)}, SurrogateKind::gp);
  REQUIRE(b.keys == std::vector<std::string>{kCed, kMuR});  // the manifest's key order; AED tied, friction fixed
  CHECK(b.tied.at("walls.aed_j_m3") == kCed);
  CHECK(b.fixed.at("walls.friction") == "0.41");
  CHECK(b.seeds_per_node == 1);
  SurrogateOptions so;
  so.kind = SurrogateKind::gp;
  std::string why;
  SurrogateLoo loo;
  const auto s = datum_surface(b, 0.1, Observable::mass_loss, so, why, &loo);
  REQUIRE(s);
  CHECK(why.empty());
  CHECK(loo.runs == 14);
  const auto probes = with_corners(scattered(40, 9), b);  // off the design's points
  auto worst = [&](const DatumSurface& g) { return largest_error(g, probes, plane); };
  CHECK(worst(*s) < 1e-8);
  SurrogateOptions constant = so;
  constant.mean = GpMean::constant;
  const auto sc = datum_surface(b, 0.1, Observable::mass_loss, constant, why);
  REQUIRE(sc);
  INFO("largest errors: linear mean " << worst(*s) << " kg, constant mean " << worst(*sc) << " kg");
  CHECK(worst(*sc) > 1e-6);
  // The same design refused by the grid surrogate, the reason named; too few runs for the GP drop the datum.
  CHECK_THAT(error_of([&] { read_base_sweep({d.string()}, SurrogateKind::grid); }),
             Catch::Contains("manifest.csv") && Catch::Contains("not a full grid") &&
                 Catch::Contains("runs at 14 of the 196 nodes") && Catch::Contains("kind = \"gp\""));
  const fs::path few = fresh("gp_few");
  std::vector<Assignment> five(runs.begin(), runs.begin() + 5);
  const BaseSweep bf = read_base_sweep({sweep_folder(few, five)}, SurrogateKind::gp);
  CHECK_FALSE(datum_surface(bf, 0.1, Observable::mass_loss, so, why));
  CHECK_THAT(why, Catch::Contains("needs 6 ok runs") && Catch::Contains("has 5"));
}

TEST_CASE("GP base surrogate: with surrogate.log_keys a linear-mean GP reproduces a response linear in log10 CED, "
          "without them it does not",
          "[diagnose]") {
  // CED sampled uniformly in log10 over [1e5, 2e6], the response exactly linear in mu_r and log10 CED. Scaled by
  // log10 the response is a plane in the GP's inputs: the GLS trend of a linear mean is the plane itself and the GP
  // mean reproduces it up to rounding (the tolerance: 1e-8 kg on values of 1.3-3.8 kg). Scaled linearly it is curved
  // in CED, and the GP only approximates it between the runs: the tolerance tells the two apart.
  const fs::path d = fresh("gp_log");
  std::vector<Assignment> runs;
  for (const auto& [m, c] : scattered_log(14, 5)) runs.push_back(run_at(m, c, 0.1));
  const BaseSweep b = read_base_sweep({sweep_folder(d, runs, log_plane)}, SurrogateKind::gp);
  REQUIRE(b.keys == std::vector<std::string>{kCed, kMuR});
  SurrogateOptions so;
  so.kind = SurrogateKind::gp;
  so.log_keys = {kCed};
  REQUIRE_NOTHROW(check_log_keys(b, so, "diag.toml"));
  std::string why;
  const auto s = datum_surface(b, 0.1, Observable::mass_loss, so, why);
  REQUIRE(s);
  const auto probes = with_corners(scattered_log(40, 9), b);  // off the design's points
  auto worst = [&](const DatumSurface& g) { return largest_error(g, probes, log_plane); };
  SurrogateOptions linear = so;
  linear.log_keys.clear();
  const auto sl = datum_surface(b, 0.1, Observable::mass_loss, linear, why);
  REQUIRE(sl);
  INFO("largest errors: log10 CED " << worst(*s) << " kg, linear CED " << worst(*sl) << " kg");
  CHECK(worst(*s) < 1e-8);
  CHECK(worst(*sl) > 1e-6);
}

TEST_CASE("GP base surrogate: surrogate.log_keys refuses a key the base sweep does not vary and a value <= 0, "
          "naming the diagnosis file, the key and the allowed keys",
          "[diagnose]") {
  std::vector<Assignment> runs;
  for (const auto& [m, c] : scattered(14, 5)) runs.push_back(run_at(m, c, 0.1));  // CED over (0, 4e5)
  const std::string dir = sweep_folder(fresh("gp_log_keys"), runs);
  const BaseSweep b = read_base_sweep({dir}, SurrogateKind::gp);
  SurrogateOptions so;
  so.kind = SurrogateKind::gp;
  auto err = [&](const std::vector<std::string>& keys) {
    so.log_keys = keys;
    return error_of([&] { check_log_keys(b, so, "diag.toml"); });
  };
  CHECK(err({kCed, kMuR}).empty());
  const auto varied = Catch::Contains("allowed: contact.ced_j_m3, contact.rolling_friction");
  CHECK_THAT(err({kCed, "walls.aed_j_m3"}),  // AED is tied to CED in this sweep, not a parameter of the fit
             Catch::Contains("diag.toml") && Catch::Contains("surrogate.log_keys: 'walls.aed_j_m3' is not a key") &&
                 Catch::Contains(dir) && Catch::Contains("tied to contact.ced_j_m3") && varied);
  CHECK_THAT(err({"walls.friction"}),
             Catch::Contains("'walls.friction' is not a key") && Catch::Contains("fixed at 0.41") && varied);
  CHECK_THAT(err({"contact.ced"}), Catch::Contains("'contact.ced' is not a key") && varied);
  runs.push_back(run_at(0.3, 0, 0.1));
  const std::string zero = sweep_folder(fresh("gp_log_zero"), runs);
  const BaseSweep bz = read_base_sweep({zero}, SurrogateKind::gp);
  so.log_keys = {kCed};
  CHECK_THAT(error_of([&] { check_log_keys(bz, so, "diag.toml"); }),
             Catch::Contains("diag.toml") &&
                 Catch::Contains("surrogate.log_keys: 'contact.ced_j_m3' takes the value 0") && Catch::Contains(zero) &&
                 Catch::Contains("allowed: keys whose values are all > 0"));
}

TEST_CASE("diagnosis report: the GP surrogate's log keys are listed in report.md and report.json", "[diagnose]") {
  const fs::path d = fresh("report_log_keys");
  Diagnosis x;  // nothing but the surrogate: the report's head
  x.surrogate.kind = SurrogateKind::gp;
  x.surrogate.log_keys = {kCed, "walls.aed_j_m3"};
  write_diagnosis(x, (d / "log").string());
  CHECK_THAT(text_of(d / "log" / "report.md"),
             Catch::Contains("by log10 for `contact.ced_j_m3`, `walls.aed_j_m3`: `surrogate.log_keys`"));
  CHECK_THAT(text_of(d / "log" / "report.json"),
             Catch::Contains("\"kernel\": \"matern52\", \"log_keys\": [\"contact.ced_j_m3\", \"walls.aed_j_m3\"]"));
  x.surrogate.log_keys.clear();
  write_diagnosis(x, (d / "lin").string());
  CHECK_THAT(text_of(d / "lin" / "report.md"), !Catch::Contains("log10"));
  CHECK_THAT(text_of(d / "lin" / "report.json"), Catch::Contains("\"log_keys\": []"));
}

TEST_CASE("base sweep: a calibration's waves and confirmation runs merge into one design, mismatches name both",
          "[diagnose]") {
  // dem-calibrate's layout (calib/calibrate/calibration.cpp): DIR/wave<k> and DIR/confirm are dem-sweep folders;
  // a wave's points run once at every opening without run.seed, its first points again with each replicate seed;
  // the confirmation runs are one point with several seeds.
  const fs::path d = fresh("merge");
  const std::vector<double> openings{0.1, 0.12};
  auto wave = [&](const std::string& name, std::uint64_t seed, int points, int replicated) {
    std::vector<Assignment> runs;
    const auto p = scattered(points, seed);
    for (const auto& [m, c] : p)
      for (double w : openings) runs.push_back(run_at(m, c, w));
    for (int i = 0; i < replicated; ++i)
      for (int s : {1, 2})
        for (double w : openings) runs.push_back(run_at(p[size_t(i)].first, p[size_t(i)].second, w, s));
    return sweep_folder(d / name, runs);
  };
  const std::string w1 = wave("wave1", 1, 8, 2), w2 = wave("wave2", 2, 6, 0);
  std::vector<Assignment> conf;
  for (int s : {21, 22, 23})
    for (double w : openings) conf.push_back(run_at(0.3, 1.5e5, w, s));
  const std::string c = sweep_folder(d / "confirm", conf);
  const BaseSweep b = read_base_sweep({w1, w2, c}, SurrogateKind::gp);
  CHECK(b.records.size() == (8 * 2 + 2 * 2 * 2) + 6 * 2 + 3 * 2);
  CHECK(b.dirs == std::vector<std::string>{w1, w2, c});
  CHECK(b.keys == std::vector<std::string>{kCed, kMuR});
  CHECK(b.tied.at("walls.aed_j_m3") == kCed);
  CHECK(b.axes[1].size() == 8 + 6 + 1);  // distinct mu_r values of the three folders
  CHECK(b.seeds_per_node == 1);          // most points run once
  CHECK(b.openings == openings);
  // The confirmation folder first: the reference is the first folder that varies a key.
  CHECK(read_base_sweep({c, w1}, SurrogateKind::gp).records.size() == 3 * 2 + 8 * 2 + 8);
  // A replicated design: every point twice at each opening.
  std::vector<Assignment> twice;
  for (const auto& [m, cc] : scattered(7, 3))
    for (int s : {1, 2}) twice.push_back(run_at(m, cc, 0.1, s));
  CHECK(read_base_sweep({sweep_folder(d / "twice", twice)}, SurrogateKind::gp).seeds_per_node == 2);
  // Mismatches: fewer varying keys, a broken tie, another fixed value, another set of keys; and kind grid.
  auto other = [&](const std::string& name, const std::function<void(Assignment&)>& change) {
    std::vector<Assignment> runs;
    for (const auto& [m, cc] : scattered(6, 4)) {
      runs.push_back(run_at(m, cc, 0.1));
      change(runs.back());
    }
    return sweep_folder(d / name, runs);
  };
  const std::string one_key = other("one_key", [](Assignment& a) { a[kMuR] = "0.3"; });
  const std::string untied = other("untied", [](Assignment& a) { a["walls.aed_j_m3"] = "0"; });
  const std::string walls = other("walls", [](Assignment& a) { a["walls.friction"] = "0.8"; });
  const std::string extra = other("extra", [](Assignment& a) { a["contact.capillary_model"] = "willett"; });
  CHECK_THAT(error_of([&] { read_base_sweep({w1, one_key}, SurrogateKind::gp); }),
             Catch::Contains(one_key + ": cannot be merged with the base sweep " + w1) &&
                 Catch::Contains("it varies contact.ced_j_m3; ties walls.aed_j_m3 = contact.ced_j_m3, the other "
                                 "varies contact.ced_j_m3, contact.rolling_friction"));
  CHECK_THAT(error_of([&] { read_base_sweep({w1, untied}, SurrogateKind::gp); }),
             Catch::Contains(untied) && Catch::Contains(w1) && Catch::Contains("walls.aed_j_m3"));
  CHECK_THAT(error_of([&] { read_base_sweep({w1, walls}, SurrogateKind::gp); }),
             Catch::Contains(walls) && Catch::Contains(w1) && Catch::Contains("walls.friction = 0.8") &&
                 Catch::Contains("fixes it at 0.41"));
  CHECK_THAT(error_of([&] { read_base_sweep({w1, extra}, SurrogateKind::gp); }),
             Catch::Contains(extra) && Catch::Contains(w1) && Catch::Contains("contact.capillary_model"));
  CHECK_THAT(error_of([&] { read_base_sweep({w1, w2}, SurrogateKind::grid); }),
             Catch::Contains(w1) && Catch::Contains(w2) && Catch::Contains("not a grid") &&
                 Catch::Contains("kind = \"gp\""));
}
