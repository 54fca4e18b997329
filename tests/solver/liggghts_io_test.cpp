/// Export of a case as a LIGGGHTS deck and import of LIGGGHTS dumps; no LIGGGHTS needed.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "solver/case/case_file.hpp"
#include "solver/core/errors.hpp"
#include "solver/io/liggghts_export.hpp"
#include "solver/io/liggghts_import.hpp"
#include "solver/sim/insertion.hpp"
#include "solver/sim/simulation.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kSmallCase = std::string(DD_SOURCE_DIR) + "/data/cases/small.toml";

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::path(DD_BINARY_DIR) / "tests" / "solver" / ("liggghts_io_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto pos = text.find(what); pos != std::string::npos; pos = text.find(what, pos + 1)) ++n;
  return n;
}

void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

/// A dump frame with shuffled columns: radius z id vz vy vx x y type omegaz omegay omegax.
std::string dump_text(long step, const std::vector<std::array<double, 4>>& atoms /* id x y z */, double r) {
  std::ostringstream os;
  os << "ITEM: TIMESTEP\n" << step << "\nITEM: NUMBER OF ATOMS\n" << atoms.size()
     << "\nITEM: BOX BOUNDS ff ff ff\n-1 1\n-1 1\n-1 1\nITEM: ATOMS radius z id vz vy vx x y type omegaz omegay omegax\n";
  for (const auto& a : atoms)
    os << r << " " << a[3] << " " << static_cast<long>(a[0]) << " 0.3 0.2 0.1 " << a[1] << " " << a[2]
       << " 1 6 5 4\n";
  return os.str();
}

}  // namespace

TEST_CASE("export writes a deck with the case's models, per-pair coefficients and walls", "[liggghts]") {
  const dd::CaseConfig c = dd::load_case(kSmallCase, {"contact.ced_j_m3=7e5", "apparatus.slot_width_m=0.03",
                                                      "walls.lower_box.friction=0.2", "walls.flaps.aed_j_m3=1e5"});
  const fs::path dir = fresh_dir("export");
  const auto res = dd::io::export_liggghts(c, dir.string(), {});
  const std::string deck = slurp(dir / "in.drawdown");
  const std::string models = "model hertz tangential history cohesion sjkr rolling_friction epsd2";
  CHECK(count(deck, "pair_style gran " + models) == 1);
  CHECK(count(deck, "fix walls all wall/gran " + models + " mesh n_meshes 3 meshes upper_box flaps lower_box") == 1);
  CHECK(count(deck, "fix walls_open all wall/gran " + models + " mesh n_meshes 2 meshes upper_box lower_box") == 1);
  // Row 1 of each matrix: particle-particle, then upper box (type 2), flaps (3), lower box (4).
  CHECK(count(deck, "coefficientFriction peratomtypepair 4 &\n    0.5 0.41 0.41 0.2 &") == 1);
  CHECK(count(deck, "cohesionEnergyDensity peratomtypepair 4 &\n    700000 700000 100000 700000 &") == 1);
  CHECK(count(deck, "coefficientRollingFriction peratomtypepair 4 &\n    0.3 0.3 0.3 0.3 &") == 1);
  CHECK(count(deck, "youngsModulus peratomtype 1e+08 1e+08 1e+08 1e+08") == 1);
  CHECK(count(deck, "coefficientRollingViscousDamping") == 0);  // EPSD only
  CHECK(count(deck, "read_data particles.data") == 1);
  CHECK(count(deck, "unfix walls\nunfix flaps") == 1);
  CHECK(count(deck, "write_dump all custom") == 4);  // settled, t = 0.2 and 0.4 after opening, end
  CHECK(count(deck, "mass(all,upper_region)") == 1);
  CHECK(count(deck, "soft_particles") == 0);
  // dt as our solver chooses it.
  std::ostringstream dt;
  dt.precision(17);
  dt << "timestep " << res.dt_s << "\n";
  CHECK(count(deck, dt.str()) == 1);
  // The Verlet skin as our solver chooses it: a Simulation of the case's smallest particle with no skin set (the
  // export wrote 0.3 R_min for a while after our solver had moved to 0.5 R_min).
  {
    dd::Particles smallest;
    smallest.add(0, dd::Vec3::Zero(), dd::min_radius(c.particles), c.particles.density_kg_m3);
    dd::SimulationSetup setup;
    setup.domain.lo = dd::Vec3::Constant(-1.0);
    setup.domain.hi = dd::Vec3::Constant(1.0);
    setup.wall_materials = {setup.particle_pair};
    const dd::Simulation sim(setup, smallest);
    const double skin_m = dd::io::liggghts_deck_input(c, {}).skin_m;
    CHECK(skin_m == sim.setup().skin_m);
    std::ostringstream line;
    line.precision(8);
    line << "neighbor " << skin_m << " bin\n";
    CHECK(count(deck, line.str()) == 1);
  }
  // STL: two triangles per rectangle (6 upper, 1 flap, 5 lower).
  CHECK(count(slurp(dir / "upper_box.stl"), "facet normal") == 12);
  CHECK(count(slurp(dir / "flaps.stl"), "facet normal") == 2);
  CHECK(count(slurp(dir / "lower_box.stl"), "facet normal") == 10);
  const std::string data = slurp(dir / "particles.data");
  CHECK(count(data, std::to_string(res.particle_count) + " atoms\n4 atom types") == 1);
  CHECK(res.particle_count > 1000);
  const auto info = dd::io::read_export_info(dir.string());
  CHECK(info.snapshot_labels.front() == "settled");
  CHECK(info.snapshot_labels.back() == "end");
  CHECK(info.open_step == std::llround(c.fill.settle_max_time_s / res.dt_s));
}

TEST_CASE("export: CDT without cohesion, EPSD damping, pack insertion with mass fractions", "[liggghts]") {
  dd::CaseConfig c = dd::load_case(kSmallCase, {"contact.rolling_model=cdt", "contact.cohesion_model=none"});
  dd::io::LiggghtsExportOptions o;
  o.insertion = dd::io::LiggghtsInsertion::kPack;
  auto in = dd::io::liggghts_deck_input(c, o);
  std::string deck = dd::io::liggghts_deck(c, o, in);
  CHECK(count(deck, "pair_style gran model hertz tangential history rolling_friction cdt\n") == 1);
  CHECK(count(deck, "cohesionEnergyDensity") == 0);
  CHECK(count(deck, "particletemplate/sphere") == 5);
  CHECK(count(deck, "particledistribution/discrete 15486101 5 pts1 ") == 1);
  CHECK(count(deck, "fix ins all insert/pack") == 1);
  CHECK(count(deck, "read_data") == 0);
  const auto classes = dd::io::liggghts_size_classes(c.particles, 5);
  double sum = 0;
  for (const auto& k : classes) sum += k.mass_fraction;
  CHECK(sum == Approx(1.0));
  CHECK(classes.front().radius_m == Approx(0.00368));
  CHECK(classes.back().mass_fraction > classes.front().mass_fraction);  // mass ~ r^3 at equal numbers

  c = dd::load_case(kSmallCase, {"contact.rolling_model=epsd", "contact.ced_j_m3=3e5"});
  deck = dd::io::liggghts_deck(c, {}, dd::io::liggghts_deck_input(c, {}));
  CHECK(count(deck, "rolling_friction epsd\n") == 1);
  CHECK(count(deck, "coefficientRollingViscousDamping peratomtypepair 4 &\n    0.3 0.3 0.3 0.3") == 1);
}

TEST_CASE("import of hand-written dumps round-trips into a run result", "[liggghts]") {
  const dd::CaseConfig c = dd::load_case(kSmallCase);
  const fs::path dir = fresh_dir("import");
  const double r = 0.004, dt = 1e-5;
  // Settled: three particles in the upper box; end: one has fallen into the lower box.
  write(dir / "a.dump", dump_text(50000, {{3, 0.01, 0.0, 0.02}, {1, -0.01, 0.0, 0.01}, {2, 0.0, 0.005, 0.03}}, r));
  write(dir / "b.dump", dump_text(60000, {{2, 0.0, 0.005, 0.03}, {3, 0.01, 0.0, 0.02}, {1, -0.01, 0.0, -0.1}}, r));
  write(dir / "mass.txt", "# time_s mass_upper_kg mass_lower_kg ke_translational_j ke_rotational_j\n"
                          "0.25 1.0 0.0 1e-3 2e-6\n0.5 1.0 0.0 1e-4 5e-6\n0.6 0.5 0.5 1e-2 1e-3\n");
  write(dir / "liggghts_export.txt", "dt_s = 1e-5\nopen_step = 50000\nmass_file = mass.txt\n"
                                     "snapshot = settled a.dump\nsnapshot = end b.dump\n");
  const auto in = dd::io::read_export_info(dir.string());
  const dd::RunResult res = dd::io::import_liggghts_run(c, in);
  REQUIRE(res.snapshots.size() == 2);
  const auto& s0 = res.snapshots[0];
  CHECK(s0.label == "settled");
  CHECK(s0.time_s == Approx(50000 * dt));
  CHECK(s0.id == std::vector<std::int64_t>{0, 1, 2});  // ours = LIGGGHTS id - 1, sorted
  CHECK(s0.x[0].x() == Approx(-0.01));
  CHECK(s0.x[2].z() == Approx(0.02));
  CHECK(s0.v[1].x() == Approx(0.1));
  CHECK(s0.w[1].x() == Approx(4.0));
  CHECK(s0.w[1].z() == Approx(6.0));
  CHECK(s0.radius[0] == Approx(r));
  const double m = 2083.0 * 4.0 / 3.0 * M_PI * r * r * r;
  CHECK(res.mass_initial_kg == Approx(3 * m));
  CHECK(res.mass_loss_kg == Approx(m));
  CHECK(res.mass_lower_kg == Approx(m));
  CHECK_FALSE(res.arching);  // a third lost, far above 10 %
  CHECK(res.flap_open_time_s == Approx(0.5));
  CHECK(res.end_time_s == Approx(0.6));
  CHECK(res.particle_count == 3);
  REQUIRE(res.loadcell.time_s.size() == 3);
  CHECK(res.loadcell.mass_lower_kg[2] == Approx(0.5));
  CHECK(std::isnan(res.loadcell.force_upper_n[0]));
  CHECK(res.max_rotational_ke_settled_j == Approx(5e-6));

  // The CLI writes a run file from the same directory.
  write(dir / "case.toml", c.resolved_toml);
  const fs::path out = dir / "run.h5";
  const std::string cmd = std::string(DEM_IMPORT_LIGGGHTS) + " --dir " + dir.string() + " --out " + out.string() +
                          " > /dev/null";
  CHECK(std::system(cmd.c_str()) == 0);
  CHECK(fs::exists(out));
}

TEST_CASE("truncated or malformed dumps are refused with file and line", "[liggghts]") {
  const fs::path dir = fresh_dir("bad");
  const std::string good = dump_text(10, {{1, 0.0, 0.0, 0.01}, {2, 0.01, 0.0, 0.01}}, 0.004);
  auto expect_error = [&](const std::string& text, const std::string& needle) {
    write(dir / "x.dump", text);
    try {
      dd::io::read_dump_custom((dir / "x.dump").string());
      FAIL("no error for: " << needle);
    } catch (const dd::ConfigError& e) {
      const std::string msg = e.what();
      INFO(msg);
      CHECK(msg.find((dir / "x.dump").string() + ":") == 0);
      CHECK(msg.find(needle) != std::string::npos);
    }
  };
  expect_error(good.substr(0, good.rfind("0.004")), "x.dump:11: file ends where atom 2 of 2 was expected");
  expect_error(good.substr(0, good.find("ITEM: ATOMS")), "ITEM: ATOMS");
  std::string bad = good;
  bad.replace(bad.find("0.3 0.2"), 3, "abc");
  expect_error(bad, "x.dump:10: bad value 'abc' in column vz");
  bad = good;
  bad.replace(bad.find("0.3 0.2"), 3, "1e999");
  expect_error(bad, "x.dump:10: bad value '1e999' in column vz");
  // A denormal, as LIGGGHTS writes for a particle at rest, is a number (strtod reports it as an underflow).
  bad = good;
  bad.replace(bad.find("0.3 0.2"), 3, "-9.83131e-311");
  write(dir / "denormal.dump", bad);
  CHECK_NOTHROW(dd::io::read_dump_custom((dir / "denormal.dump").string()));
  bad = good;
  bad.replace(bad.find(" omegax"), 7, "");
  expect_error(bad, "column 'omegax' missing");
  bad = good;
  bad.replace(bad.rfind(" 4\n"), 2, "");
  expect_error(bad, "x.dump:11: expected 12 values, found 11");
  expect_error("", "no frame");
  CHECK(dd::io::read_dump_custom([&] {
          write(dir / "ok.dump", good + good);
          return (dir / "ok.dump").string();
        }()).size() == 2);

  write(dir / "m.txt", "# t m\n0.1 0.5\n0.2 x\n");
  CHECK_THROWS_WITH(dd::io::read_mass_file((dir / "m.txt").string()), Catch::Contains("m.txt:3: bad number 'x'"));

  // The CLI: exit 2 and no run file.
  const dd::CaseConfig c = dd::load_case(kSmallCase);
  write(dir / "case.toml", c.resolved_toml);
  write(dir / "s.dump", good);
  write(dir / "e.dump", good.substr(0, good.size() - 10));
  write(dir / "liggghts_export.txt", "dt_s = 1e-5\nsnapshot = settled s.dump\nsnapshot = end e.dump\n");
  const fs::path out = dir / "run.h5";
  const std::string cmd = std::string(DEM_IMPORT_LIGGGHTS) + " --dir " + dir.string() + " --out " + out.string() +
                          " 2> " + (dir / "err.txt").string();
  const int rc = std::system(cmd.c_str());
  CHECK(WIFEXITED(rc));
  CHECK(WEXITSTATUS(rc) == 2);
  CHECK_FALSE(fs::exists(out));
  CHECK_FALSE(fs::exists(dir / "run.h5.part"));
  CHECK(slurp(dir / "err.txt").find("e.dump:11:") != std::string::npos);
}
