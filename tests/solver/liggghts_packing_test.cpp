/// A packing for fill.packing_file from a LIGGGHTS dump (dem-import-liggghts --packing-out), dumps in a deck's own
/// frame (--frame-offset); no LIGGGHTS needed.
#include <catch2/catch.hpp>
#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "solver/case/case_file.hpp"
#include "solver/core/errors.hpp"
#include "solver/io/h5.hpp"
#include "solver/io/liggghts_import.hpp"
#include "solver/io/run_file.hpp"
#include "solver/sim/insertion.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kSmallCase = std::string(DD_SOURCE_DIR) + "/data/cases/small.toml";
/// small.toml's upper box is 0.12 x 0.04 m: a deck with its upper floor at z = 0.1 m, its depth from y = 0 to
/// 0.04 m and the slot centred on x = 0 has our origin at (0, 0.02, 0.1).
const dd::Vec3 kDeckOrigin(0.0, 0.02, 0.1);

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::path(DD_BINARY_DIR) / "tests" / "solver" / ("liggghts_packing_" + name);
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

struct Atom {
  std::int64_t id;  ///< LIGGGHTS id
  dd::Vec3 x;       ///< in the deck's frame
  double r;
};

/// A dump frame as LIGGGHTS's write_dump writes it: 6 significant digits, atoms in the given (shuffled) order.
std::string dump_text(long step, const std::vector<Atom>& atoms, bool with_motion = true) {
  std::ostringstream os;
  os << "ITEM: TIMESTEP\n" << step << "\nITEM: NUMBER OF ATOMS\n" << atoms.size()
     << "\nITEM: BOX BOUNDS ff ff ff\n-0.2 0.2\n-0.2 0.2\n-0.2 0.4\nITEM: ATOMS id type x y z "
     << (with_motion ? "vx vy vz omegax omegay omegaz radius\n" : "radius\n");
  char b[256];
  for (const auto& a : atoms) {
    std::snprintf(b, sizeof b, "%lld 1 %g %g %g", static_cast<long long>(a.id), a.x.x(), a.x.y(), a.x.z());
    os << b << (with_motion ? " 0.01 -0.02 0.03 1 2 3" : "");
    std::snprintf(b, sizeof b, " %g\n", a.r);
    os << b;
  }
  return os.str();
}

/// A known set of particles: the jittered lattice our insertion builds for small.toml, in the deck's frame,
/// shuffled, with LIGGGHTS ids (ours + 1).
std::vector<Atom> known_atoms(const dd::CaseConfig& c, std::int64_t n) {
  const auto ins = dd::insert_upper_box(c, n);
  std::vector<Atom> atoms;
  for (std::size_t i = 0; i < ins.particles.size(); ++i)
    atoms.push_back({ins.particles.id[i] + 1, ins.particles.x[i] + kDeckOrigin, ins.particles.radius[i]});
  std::shuffle(atoms.begin(), atoms.end(), std::mt19937(5));
  return atoms;
}

void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

/// Runs dem-import-liggghts; returns its exit code (stdout and stderr to `log`).
int import_cli(const std::string& args, const fs::path& log) {
  const std::string cmd = std::string(DEM_IMPORT_LIGGGHTS) + " " + args + " > " + log.string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::size_t lines(const std::string& s) { return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n')); }

}  // namespace

TEST_CASE("a LIGGGHTS dump becomes a packing that the solver's packing reader reads back", "[liggghts][packing]") {
  const dd::CaseConfig c = dd::load_case(kSmallCase);
  const fs::path dir = fresh_dir("roundtrip");
  const auto atoms = known_atoms(c, 300);
  REQUIRE(atoms.size() == 300);
  const bool motion = GENERATE(true, false);  // the run import's columns, or positions and radii only
  INFO("velocity columns: " << motion);
  write(dir / "settled.dump", dump_text(5, atoms, motion));
  const fs::path pack = dir / "pack.h5";
  REQUIRE(import_cli("--dump " + (dir / "settled.dump").string() + " --case " + kSmallCase +
                         " --frame-offset 0,0.02,0.1 --packing-out " + pack.string(),
                     dir / "ok.log") == 0);
  CHECK(slurp(dir / "ok.log").find("packing of 300 particles") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "pack.h5.part"));
  {
    auto f = dd::h5::open_file(pack.string());
    CHECK(dd::h5::read_attr_string(f, "format") == "drawdown-dem-packing");
  }
  const dd::io::Packing pk = dd::io::read_packing(pack.string(), c);
  REQUIRE(pk.particles.size() == atoms.size());
  std::vector<Atom> by_id = atoms;
  std::sort(by_id.begin(), by_id.end(), [](const Atom& a, const Atom& b) { return a.id < b.id; });
  double top = 0.0;
  for (std::size_t i = 0; i < by_id.size(); ++i) {
    const Atom& a = by_id[i];
    INFO("LIGGGHTS id " << a.id);
    CHECK(pk.particles.id[i] == a.id - 1);
    const dd::Vec3 truth = a.x - kDeckOrigin;
    for (int k = 0; k < 3; ++k)  // 6 significant digits of the dump's coordinate
      CHECK(std::abs(pk.particles.x[i][k] - truth[k]) <= 5e-6 * std::abs(a.x[k]) + 1e-12);
    CHECK(std::abs(pk.particles.radius[i] - a.r) <= 5e-6 * a.r);
    CHECK(pk.particles.v[i].norm() == 0.0);  // velocities are dropped: a packing starts at rest
    top = std::max(top, truth.z() + a.r);
  }
  CHECK(pk.fill_top_z_m == Approx(top).margin(1e-6));
}

TEST_CASE("dem-import-liggghts --packing-out refuses dumps that do not fit the case", "[liggghts][packing]") {
  const dd::CaseConfig c = dd::load_case(kSmallCase);
  const fs::path dir = fresh_dir("refused");
  const auto atoms = known_atoms(c, 100);
  const fs::path pack = dir / "pack.h5";
  auto refused = [&](const std::vector<Atom>& a, const std::string& extra, const std::string& needle) {
    write(dir / "d.dump", dump_text(7, a));
    const int rc = import_cli("--dump " + (dir / "d.dump").string() + " --case " + kSmallCase + " " + extra +
                                  " --packing-out " + pack.string(),
                              dir / "err.log");
    const std::string log = slurp(dir / "err.log");
    INFO(log);
    CHECK(rc == 2);
    CHECK(log.find(needle) != std::string::npos);
    CHECK(lines(log) == 1);
    CHECK_FALSE(fs::exists(pack));
    CHECK_FALSE(fs::exists(dir / "pack.h5.part"));
  };
  const std::string offset = "--frame-offset 0,0.02,0.1";
  // The atom on line 10 of the dump (the first atom) moved beside the upper box (|x| <= 0.06 m).
  std::vector<Atom> a = atoms;
  a[0].x.x() = 0.07;
  refused(a, offset, "d.dump:10: atom id " + std::to_string(a[0].id) + ": centre (0.07, ");
  refused(a, offset, "lies outside the upper box");
  // Below the upper floor: a dump after the flaps opened.
  a = atoms;
  a[3].x.z() = 0.05;
  refused(a, offset, "d.dump:13: atom id " + std::to_string(a[3].id));
  // The centre inside, but the sphere well into the side wall.
  a = atoms;
  a[1].x.x() = 0.0595;
  refused(a, offset, "reaches");
  // The frame not given: the depth 0..0.04 m of the deck is outside ours (-0.02..0.02 m).
  refused(atoms, "", "check --frame-offset and the case");
  // A radius outside small.toml's 3.6-4.4 mm.
  a = atoms;
  a[2].r = 0.005;
  refused(a, offset, "radius 0.005 m is outside the case's distribution [0.0036, 0.0044] m");
  // The same id twice.
  a = atoms;
  a[5].id = a[6].id;
  refused(a, offset, "appears twice");
  // Bad frame offsets: the option named.
  refused(atoms, "--frame-offset 0,0.02", "--frame-offset: expected 3 components");
  refused(atoms, "--frame-offset 0,nan,0.1", "--frame-offset: component 2");
  refused(atoms, "--frame-offset 0,0.02,0.1,0", "--frame-offset: expected 3 components");
  // The good dump passes (so the refusals above are the dump's fault, not the command's).
  write(dir / "d.dump", dump_text(7, atoms));
  CHECK(import_cli("--dump " + (dir / "d.dump").string() + " --case " + kSmallCase + " " + offset +
                       " --packing-out " + pack.string(),
                   dir / "ok.log") == 0);
  CHECK(fs::exists(pack));
}

TEST_CASE("dem-import-liggghts: --frame-offset moves the run import's snapshots, "
          "--packing-out takes the deck's settled dump",
          "[liggghts][packing]") {
  const dd::CaseConfig c = dd::load_case(kSmallCase);
  const fs::path dir = fresh_dir("deck");
  const auto settled = known_atoms(c, 50);
  std::vector<Atom> end = settled;
  end.resize(40);
  for (auto& a : end) a.x.z() -= 0.12;  // the first 40 fell through the slot, into the lower box
  Atom spill = settled[45];
  spill.x.x() = 0.2;  // and one lies beside the lower box (0.24 m wide)
  spill.x.z() = 0.05;
  end.push_back(spill);
  write(dir / "a.dump", dump_text(50000, settled));
  write(dir / "b.dump", dump_text(60000, end));
  write(dir / "liggghts_export.txt",
        "dt_s = 1e-5\nopen_step = 50000\nsnapshot = settled a.dump\nsnapshot = end b.dump\n");
  write(dir / "case.toml", c.resolved_toml);

  dd::io::LiggghtsImportInputs in = dd::io::read_export_info(dir.string());
  in.frame_offset_m = kDeckOrigin;
  const dd::RunResult r = dd::io::import_liggghts_run(c, in);
  REQUIRE(r.snapshots.size() == 2);
  const auto ins = dd::insert_upper_box(c, 50);
  for (std::size_t i = 0; i < 50; ++i)
    for (int k = 0; k < 3; ++k) CHECK(r.snapshots[0].x[i][k] == Approx(ins.particles.x[i][k]).margin(1e-6));
  CHECK(r.mass_initial_kg > 0.0);  // all 50 in the upper box of our frame

  const fs::path out = dir / "run.h5", pack = dir / "pack.h5";
  REQUIRE(import_cli("--dir " + dir.string() + " --frame-offset 0,0.02,0.1 --out " + out.string() +
                         " --packing-out " + pack.string(),
                     dir / "both.log") == 0);
  const std::string log = slurp(dir / "both.log");
  INFO(log);
  CHECK(log.find("note: snapshot 'end' (" + (dir / "b.dump").string() +
                 "): 1 of 41 particles (2.44 %) outside the apparatus") != std::string::npos);
  CHECK(log.find("snapshot 'settled'") == std::string::npos);
  CHECK(fs::exists(out));
  CHECK(dd::io::read_packing(pack.string(), c).particles.size() == 50);  // the settled dump, not the end

  SECTION("--packing-out alone, or neither output") {
    fs::remove(pack);
    CHECK(import_cli("--dir " + dir.string() + " --frame-offset 0,0.02,0.1 --packing-out " + pack.string(),
                     dir / "p.log") == 0);
    CHECK(fs::exists(pack));
    CHECK(import_cli("--dir " + dir.string(), dir / "none.log") == 2);
    CHECK(slurp(dir / "none.log").find("--packing-out") != std::string::npos);
    CHECK(import_cli("--dump " + (dir / "a.dump").string() + " --packing-out " + pack.string(),
                     dir / "nocase.log") == 2);
    CHECK(slurp(dir / "nocase.log").find("--case") != std::string::npos);
  }
}
