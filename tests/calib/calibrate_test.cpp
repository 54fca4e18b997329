// dem-calibrate's statistics: the GP emulator against hand-computed closed forms, leave-one-out against refitting,
// maximum likelihood, implausibility and NROY on analytic toys with a known answer, the posterior's principal axes,
// and the calibration file's validation.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <random>

#include "calib/calibrate/calibration.hpp"
#include "calib/calibrate/config.hpp"
#include "calib/calibrate/gp.hpp"
#include "calib/calibrate/history.hpp"
#include "calib/calibrate/posterior.hpp"
#include "calib/errors.hpp"
#include "calib/sweep/sampling.hpp"
#include "tests/calib/test_files.hpp"

using namespace dd::calib;
namespace fs = std::filesystem;

namespace {

Eigen::MatrixXd col(std::initializer_list<double> v) {
  Eigen::MatrixXd X(v.size(), 1);
  int i = 0;
  for (double x : v) X(i++, 0) = x;
  return X;
}

Eigen::VectorXd vec(std::initializer_list<double> v) {
  Eigen::VectorXd y(v.size());
  int i = 0;
  for (double x : v) y[i++] = x;
  return y;
}

GpHyper hyper(std::vector<double> len, double signal, double nugget) {
  GpHyper h;
  h.length = std::move(len);
  h.signal_var = signal;
  h.nugget_var = nugget;
  return h;
}

/// A field of d unit-range parameters and nothing else: enough for the implausibility and posterior functions.
CalibrationConfig unit_field(int d) {
  CalibrationConfig c;
  for (int j = 0; j < d; ++j) {
    CalParameter p;
    p.key = "toy.x" + std::to_string(j);
    c.params.push_back(p);
  }
  c.candidates = 20000;
  c.max_batches = 1;
  return c;
}

/// An emulator of f on an n-point LHS of the unit cube, fitted by maximum likelihood.
Emulator toy_emulator(const std::function<double(const Eigen::VectorXd&)>& f, int n, int d, const EmTarget& t) {
  const auto pts = latin_hypercube(n, d, 11);
  Eigen::MatrixXd X(n, d);
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < d; ++j) X(i, j) = pts[i][j];
    y[i] = f(X.row(i).transpose());
  }
  Emulator e;
  e.target = t;
  e.gp = Gp::fit_ml(X, y, GpFitOptions{});
  e.var_seed = 0;
  return e;
}

}  // namespace

// Reference numbers computed independently in plain Python (3x3 inverse by Gauss-Jordan) from the formulas
// K = k(X, X) + 0.01 I, beta = 1'K^-1 y / 1'K^-1 1, mean = beta + k*'K^-1 (y - beta),
// var = k** - k*'K^-1 k* + (1 - 1'K^-1 k*)^2 / 1'K^-1 1 (Rasmussen & Williams 2006, eq. 2.42 with a GLS mean).
TEST_CASE("GP: mean and variance equal the closed form on 3 points (squared exponential)", "[calibrate][gp]") {
  const Gp gp = Gp::fit_fixed(col({0.1, 0.5, 0.9}), vec({1.0, 2.0, 0.5}), GpKernel::sqexp, hyper({0.3}, 2.0, 0.01));
  CHECK(gp.mean_constant() == Approx(0.938816428194702).epsilon(1e-12));
  const double x[] = {0.3, 0.7, 1.0};
  const double mean[] = {1.70366596701985, 1.36293542123575, 0.289951241852812};
  const double var[] = {0.158571728570105, 0.158571728570105, 0.180777612674087};
  for (int k = 0; k < 3; ++k) {
    const GpPrediction p = gp.predict(vec({x[k]}));
    CHECK(p.mean == Approx(mean[k]).epsilon(1e-10));
    CHECK(p.var == Approx(var[k]).epsilon(1e-9));
  }
  CHECK(gp.neg_log_likelihood() == Approx(4.19717198004708).epsilon(1e-10));
}

TEST_CASE("GP: mean and variance equal the closed form on 3 points (Matern 5/2)", "[calibrate][gp]") {
  const Gp gp = Gp::fit_fixed(col({0.1, 0.5, 0.9}), vec({1.0, 2.0, 0.5}), GpKernel::matern52, hyper({0.3}, 2.0, 0.01));
  CHECK(gp.mean_constant() == Approx(1.01363996828261).epsilon(1e-12));
  const double x[] = {0.3, 0.7, 1.0};
  const double mean[] = {1.61267109554317, 1.30475561719614, 0.408629605534868};
  const double var[] = {0.425917127251172, 0.425917127251171, 0.32785013485915};
  for (int k = 0; k < 3; ++k) {
    const GpPrediction p = gp.predict(vec({x[k]}));
    CHECK(p.mean == Approx(mean[k]).epsilon(1e-10));
    CHECK(p.var == Approx(var[k]).epsilon(1e-9));
  }
  CHECK(gp.neg_log_likelihood() == Approx(4.17418937904339).epsilon(1e-10));
  // Matern 5/2 at r = 1: (1 + sqrt 5 + 5/3) exp(-sqrt 5), times the signal variance.
  CHECK(gp_kernel(GpKernel::matern52, hyper({0.3}, 2.0, 0), vec({0.0}), vec({0.3})) ==
        Approx(2 * (1 + std::sqrt(5.0) + 5.0 / 3) * std::exp(-std::sqrt(5.0))));
}

TEST_CASE("GP: a linear mean adds its trend and the trend's uncertainty (closed form, 3 points)", "[calibrate][gp]") {
  // H = [1, x]: beta = (H'K^-1 H)^-1 H'K^-1 y; var gets R'(H'K^-1 H)^-1 R with R = h(x) - H'K^-1 k*.
  const Gp gp = Gp::fit_fixed(col({0.1, 0.5, 0.9}), vec({1.0, 2.0, 0.5}), GpKernel::sqexp, hyper({0.3}, 2.0, 0.01),
                              GpMean::linear);
  REQUIRE(gp.mean_coefficients().size() == 2);
  CHECK(gp.mean_coefficients()[0] == Approx(1.2513164281947).epsilon(1e-10));
  CHECK(gp.mean_coefficients()[1] == Approx(-0.625).epsilon(1e-10));
  const GpPrediction a = gp.predict(vec({0.3})), b = gp.predict(vec({1.0}));
  CHECK(a.mean == Approx(1.6583006941278).epsilon(1e-10));
  CHECK(a.var == Approx(0.190723888502823).epsilon(1e-9));
  CHECK(b.mean == Approx(0.216804335460131).epsilon(1e-10));
  CHECK(b.var == Approx(0.264367747263595).epsilon(1e-9));
}

TEST_CASE("GP: leave-one-out equals refitting without the point", "[calibrate][gp]") {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  const int n = 9;
  Eigen::MatrixXd X(n, 2);
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) {
    X(i, 0) = u(rng);
    X(i, 1) = u(rng);
    y[i] = std::sin(3 * X(i, 0)) + X(i, 1) * X(i, 1);
  }
  const GpHyper h = hyper({0.4, 0.6}, 1.0, 1e-3);
  for (GpMean mean : {GpMean::constant, GpMean::linear}) {  // the bordered system with a 1- and a 3-column basis
    const Gp gp = Gp::fit_fixed(X, y, GpKernel::matern52, h, mean);
    const GpLoo loo = gp.loo();
    for (int i = 0; i < n; ++i) {
      Eigen::MatrixXd Xi(n - 1, 2);
      Eigen::VectorXd yi(n - 1);
      for (int k = 0, r = 0; k < n; ++k)
        if (k != i) Xi.row(r) = X.row(k), yi[r++] = y[k];
      const GpPrediction p = Gp::fit_fixed(Xi, yi, GpKernel::matern52, h, mean).predict(X.row(i).transpose());
      CHECK(loo.mean[i] == Approx(p.mean).epsilon(1e-8));
      CHECK(loo.var[i] == Approx(p.var + h.nugget_var).epsilon(1e-8));  // predicting an observation
      CHECK(loo.z[i] == Approx((y[i] - p.mean) / std::sqrt(p.var + h.nugget_var)).epsilon(1e-7));
    }
  }
}

TEST_CASE("GP: maximum likelihood beats nearby hyperparameters and predicts a smooth function", "[calibrate][gp]") {
  const int n = 14;
  Eigen::MatrixXd X(n, 1);
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) {
    X(i, 0) = (i + 0.5) / n;
    y[i] = std::sin(2 * M_PI * X(i, 0));
  }
  const Gp gp = Gp::fit_ml(X, y, GpFitOptions{});
  const GpHyper h = gp.hyper();
  for (double f : {0.8, 1.25}) {
    GpHyper a = h;
    a.length[0] *= f;
    CHECK(gp.neg_log_likelihood() <= Gp::fit_fixed(X, y, gp.kernel(), a).neg_log_likelihood() + 1e-9);
    GpHyper b = h;
    b.signal_var *= f;
    CHECK(gp.neg_log_likelihood() <= Gp::fit_fixed(X, y, gp.kernel(), b).neg_log_likelihood() + 1e-9);
  }
  for (double x : {0.11, 0.37, 0.62, 0.9}) {
    const GpPrediction p = gp.predict(vec({x}));
    CHECK(p.mean == Approx(std::sin(2 * M_PI * x)).margin(0.02));
    CHECK(std::sqrt(p.var) < 0.05);
  }
}

TEST_CASE("GP: the nugget estimated by maximum likelihood finds the noise", "[calibrate][gp]") {
  std::mt19937 rng(9);
  std::normal_distribution<double> noise(0, 0.1);
  const int n = 60;
  Eigen::MatrixXd X(n, 1);
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) {
    X(i, 0) = (i + 0.5) / n;
    y[i] = 2 * X(i, 0) + noise(rng);
  }
  const Gp gp = Gp::fit_ml(X, y, GpFitOptions{});
  CHECK(std::sqrt(gp.hyper().nugget_var) == Approx(0.1).margin(0.03));
  int cover = 0;
  for (double z : gp.loo().z) cover += std::abs(z) <= 2;
  CHECK(cover >= 0.85 * n);
}

TEST_CASE("implausibility: formula, one-sided arching, max and second max", "[calibrate][history]") {
  Emulator e;
  e.target.z = 10;
  e.target.var_meas = 0.5;
  e.target.var_model = 1.0;
  e.var_seed = 0.5;
  CHECK(implausibility(e, 13, 2.0, 0.1) == Approx(3.0 / 2.0));  // |10 - 13| / sqrt(2 + 0.5 + 0.5 + 1)
  Emulator a;
  a.target.arching = true;
  a.target.z = 1;  // the experiment arched
  CHECK(implausibility(a, 0.8, 0.0, 0.1) == 0.0);                    // on the right side of 0.5
  CHECK(implausibility(a, 0.2, 0.0, 0.1) == Approx(3.0));            // 0.3 / 0.1
  a.target.z = 0;                                                    // it flowed
  CHECK(implausibility(a, 0.2, 0.0, 0.1) == 0.0);
  // Three constant emulators at implausibility 1, 2 and 4 (mean offsets over unit sd).
  CalibrationConfig c = unit_field(1);
  EmulatorSet s;
  for (double off : {1.0, 2.0, 4.0}) {
    EmTarget t;
    t.z = off;
    t.var_model = 1.0;
    Emulator k;
    k.target = t;
    k.gp = Gp::fit_fixed(col({0.0, 1.0}), vec({0.0, 0.0}), GpKernel::sqexp, hyper({1.0}, 1e-12, 1e-12));
    s.ems.push_back(k);
  }
  Eigen::VectorXd comb;
  Eigen::MatrixXd per;
  implausibility_many(s, col({0.5}), c, &per, comb);
  CHECK(per(0, 2) == Approx(4.0).epsilon(1e-6));
  CHECK(comb[0] == Approx(4.0).epsilon(1e-6));
  c.combine = Combine::second_max;
  implausibility_many(s, col({0.5}), c, &per, comb);
  CHECK(comb[0] == Approx(2.0).epsilon(1e-6));
}

// Toy simulator f(u) = u0 + u1 on the unit square, measured z = 1 with a band of +-0.2 read as 3 sd (no seed
// noise): with an exact emulator NROY is the strip |u0 + u1 - 1| <= 0.2, of area 1 - 0.8^2 = 0.36.
TEST_CASE("history matching: NROY of an analytic toy has the known area and shape", "[calibrate][history]") {
  CalibrationConfig c = unit_field(2);
  EmTarget t;
  t.z = 1;
  t.half_width = 0.2;
  t.var_model = (0.2 / 3) * (0.2 / 3);
  EmulatorSet s;
  s.wave = 1;
  s.ems.push_back(toy_emulator([](const Eigen::VectorXd& u) { return u[0] + u[1]; }, 20, 2, t));
  const std::vector<EmulatorSet> waves{s};
  const NroySample n = sample_nroy(waves, c, 1000000, 3);
  CHECK(n.drawn == 20000);
  CHECK(n.fraction() == Approx(0.36).margin(0.015));
  for (int q = 0; q < n.points.rows(); ++q) CHECK(std::abs(n.points(q, 0) + n.points(q, 1) - 1) < 0.21);
  Eigen::MatrixXd probe(2, 2);
  probe << 0.5, 0.5, 0.9, 0.9;
  const Eigen::VectorXd I = nroy_implausibility(waves, probe, c);
  CHECK(I[0] < 0.1);
  CHECK(I[1] == Approx(0.8 / (0.2 / 3)).epsilon(0.02));
  // Posterior: the strip's long axis (1, -1) is not constrained, the short one (1, 1) is.
  const Posterior p = posterior(waves, n, Eigen::MatrixXd(), c);
  REQUIRE(p.axes.size() == 2);
  CHECK(std::abs(p.axes[0].direction[0] + p.axes[0].direction[1]) < 0.1);
  CHECK(p.axes[0].ratio > 0.8);
  CHECK(p.axes[1].ratio < 0.2);
  CHECK(p.best_in_nroy);
  CHECK(p.best_u[0] + p.best_u[1] == Approx(1).margin(0.02));
  CHECK(in_credible_region(p, waves, vec({0.5, 0.5}), c));
  CHECK_FALSE(in_credible_region(p, waves, vec({0.9, 0.9}), c));
}

TEST_CASE("history matching: a second wave's emulator refocuses NROY (intersection over waves)",
          "[calibrate][history]") {
  CalibrationConfig c = unit_field(2);
  EmTarget t1;
  t1.z = 1;
  t1.var_model = (0.2 / 3) * (0.2 / 3);
  EmTarget t2 = t1;
  t2.z = 0.5;  // a second observable u0 - u1 + 0.5 = 0.5 -> the diagonal u0 = u1
  EmulatorSet w1, w2;
  w1.ems.push_back(toy_emulator([](const Eigen::VectorXd& u) { return u[0] + u[1]; }, 20, 2, t1));
  w2.ems.push_back(toy_emulator([](const Eigen::VectorXd& u) { return u[0] - u[1] + 0.5; }, 20, 2, t2));
  const NroySample n = sample_nroy({w1, w2}, c, 1000000, 4);
  // The square |u0 + u1 - 1| <= 0.2, |u0 - u1| <= 0.2: area 2 * 0.2 * 0.2 = 0.08.
  CHECK(n.fraction() == Approx(0.08).margin(0.01));
  const auto pts = spread_points(n.points, {{0.5, 0.5}}, 4);
  REQUIRE(pts.size() == 4);
  for (const auto& q : pts) CHECK(std::hypot(q[0] - 0.5, q[1] - 0.5) > 0.1);  // away from the existing point
}

namespace {

struct CalFiles {
  fs::path dir;
  std::string write_cal(const std::string& body) {
    return test::write(dir / "cal.toml", "base_case = \"base.toml\"\nmeasurements = \"meas.toml\"\n" + body);
  }
};

CalFiles cal_files(const std::string& name) {
  CalFiles f{test::fresh_dir("calibrate", name)};
  test::write(f.dir / "base.toml", "[contact]\nfriction_pp = 0.5\n");
  test::write(f.dir / "meas.toml", "[[opening]]\nslot_width_m = 0.12\nmass_loss_kg = { mean = 2.0 }\n");
  return f;
}

const char* kParam = "[[parameter]]\nkey = \"contact.friction_pp\"\nrange = [0.3, 1.0]\n";

std::string error_of(const std::string& path) {
  try {
    read_calibration(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("calibration file: defaults, and errors that name the file, key and allowed range", "[calibrate][config]") {
  CalFiles f = cal_files("config");
  const CalibrationConfig c = read_calibration(f.write_cal(kParam));
  CHECK(c.dim() == 1);
  CHECK(c.openings == std::vector<double>{0.12});
  CHECK(c.cutoff == 3.0);
  CHECK(c.band_sigmas == 3.0);
  auto err = [&](const std::string& body) { return error_of(f.write_cal(body)); };
  CHECK_THAT(err(std::string(kParam) + "[implausibility]\ncutoff = 20\n"),
             Catch::Contains("cal.toml") && Catch::Contains("implausibility.cutoff = 20 outside [0.5, 10]"));
  CHECK_THAT(err(std::string(kParam) + "[waves]\nfirst_pts = 3\n"), Catch::Contains("unknown key 'waves.first_pts'"));
  CHECK_THAT(err("[[parameter]]\nkey = \"walls.aed_j_m3\"\nrange = [0, 1e6]\nlog = true\n"),
             Catch::Contains("needs lo > 0 with log = true"));
  CHECK_THAT(err(std::string(kParam) + "[observables]\nopenings = [0.2]\n"),
             Catch::Contains("0.2 m is not an opening"));
  CHECK_THAT(err(std::string(kParam) + "[stop]\nruns = 10\n"), Catch::Contains("stop.runs = 10 is less than wave 1"));
  CHECK_THAT(err(std::string(kParam) + "[[check]]\nname = \"x\"\nset = { \"contact.friction_pp\" = 2.0 }\n"),
             Catch::Contains("outside its range [0.3, 1]"));
  CHECK_THAT(err("seed = 1\n"), Catch::Contains("no [[parameter]] tables"));
}

TEST_CASE("plan: bad input exits with InputError and writes nothing", "[calibrate][config]") {
  CalFiles f = cal_files("plan_bad");
  CalibrateRequest r;
  r.verb = "plan";
  r.config = f.write_cal(std::string(kParam) + "[sampling]\ncandidates = 5\n");
  r.dir = (f.dir / "out").string();
  std::ostringstream out;
  CHECK_THROWS_AS(calibrate_main(r, out), InputError);
  CHECK_FALSE(fs::exists(f.dir / "out"));
  r.config = f.write_cal(kParam);
  calibrate_main(r, out);
  CHECK(fs::exists(f.dir / "out" / "wave1" / "manifest.csv"));
  CHECK(fs::exists(f.dir / "out" / "calibration.toml"));
  calibrate_main(r, out);  // the same plan again: nothing to do
  CHECK_THAT(out.str(), Catch::Contains("already planned"));
  r.config = f.write_cal("seed = 7\n" + std::string(kParam));
  CHECK_THROWS_AS(calibrate_main(r, out), InputError);  // a different calibration in the same folder
}

TEST_CASE("plan: the solver's --check refuses an unknown case key before anything is written", "[calibrate][config]") {
  CalFiles f = cal_files("plan_check");
  // A stand-in for dem-run --check: exit 2 with dem-run's message when a --set names contact.bogus.
  const std::string solver =
      test::write(f.dir / "check.sh",
                  "#!/bin/sh\ncase \"$*\" in *contact.bogus*) echo \"unknown key 'contact.bogus'\"; "
                  "exit 2;; esac\necho valid\n");
  fs::permissions(solver, fs::perms::owner_exec, fs::perm_options::add);
  CalibrateRequest r;
  r.verb = "plan";
  r.check_solver = solver;
  r.dir = (f.dir / "out").string();
  r.config = f.write_cal("[fixed]\n\"contact.bogus\" = 1\n" + std::string(kParam));
  std::ostringstream out;
  try {
    calibrate_main(r, out);
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK_THAT(e.what(), Catch::Contains("cal.toml") && Catch::Contains("unknown key 'contact.bogus'"));
  }
  CHECK_FALSE(fs::exists(f.dir / "out"));
  r.config = f.write_cal(kParam);
  calibrate_main(r, out);
  CHECK(fs::exists(f.dir / "out" / "wave1" / "manifest.csv"));
}

TEST_CASE("history matching: an arching constraint nothing has met yet rules out only the runs' neighbourhood",
          "[calibrate][history]") {
  // Wave 1 of 12 points in 4-D: none arched at an opening where the experiment arched. The runs themselves are
  // ruled out; far from them the indicator's prior keeps the field open for the next wave.
  CalibrationConfig c = unit_field(4);
  c.openings = {0.09};
  c.restarts = 2;
  EmTarget t;
  t.slot_width_m = 0.09;
  t.arching = true;
  t.z = 1;
  std::vector<RunPoint> runs;
  for (const auto& u : latin_hypercube(12, 4, 5)) {
    RunPoint r;
    r.wave = 1;
    r.run_id = r.point_id = std::to_string(runs.size());
    r.u = u;
    r.slot_width_m = 0.09;
    r.record.status = RunStatus::ok;
    r.record.arching = false;
    runs.push_back(r);
  }
  const EmulatorSet s = fit_emulators({t}, runs, 1, c);
  REQUIRE(s.ems.size() == 1);
  const Eigen::VectorXd at_run = Eigen::Map<const Eigen::VectorXd>(runs[0].u.data(), 4);
  CHECK(nroy_implausibility({s}, at_run.transpose(), c)[0] > c.cutoff);
  const NroySample n = sample_nroy({s}, c, 1000000, 8);
  CHECK(n.fraction() > 0.05);
  CHECK(n.fraction() < 0.95);
}
