#include <catch2/catch.hpp>

#include "postproc/errors.hpp"
#include "postproc/io/liggghts_dump.hpp"
#include "tests/postproc/test_helpers.hpp"

using namespace dd::postproc;

namespace {
const char* kTwoFrames =
    "ITEM: TIMESTEP\n100\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff ff\n-1 1\n-1 1\n-1 1\n"
    "ITEM: ATOMS radius z vx id y x type\n0.003 0.5 0 1 0.1 0.2 1\n0.004 0.6 0 2 0.1 0.3 1\n"
    "ITEM: TIMESTEP\n200\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff ff\n-1 1\n-1 1\n-1 1\n"
    "ITEM: ATOMS radius z vx id y x type\n0.005 0.7 0 1 0.2 0.4 1\n";
}

TEST_CASE("dump columns in any order, last frame by default, or by timestep", "[postproc][dump]") {
  const std::string dir = test::fresh_dir("dump_order");
  test::write_file(dir + "/d.dump", kTwoFrames);
  const DumpFrame last = read_liggghts_dump(dir + "/d.dump");
  CHECK(last.timestep == 200);
  REQUIRE(last.particles.size() == 1);
  CHECK(last.particles.position_m[0].x() == Approx(0.4));
  CHECK(last.particles.position_m[0].z() == Approx(0.7));
  CHECK(last.particles.radius_m[0] == Approx(0.005));
  const DumpFrame first = read_liggghts_dump(dir + "/d.dump", 100);
  REQUIRE(first.particles.size() == 2);
  CHECK(first.particles.position_m[1].y() == Approx(0.1));
  CHECK(list_dump_timesteps(dir + "/d.dump") == std::vector<long>{100, 200});
  CHECK_THROWS_WITH(read_liggghts_dump(dir + "/d.dump", 300), Catch::Contains("no frame with timestep 300"));
}

TEST_CASE("truncated dump, missing column, empty file: InputError naming file and problem", "[postproc][dump]") {
  const std::string dir = test::fresh_dir("dump_bad");
  std::string text = kTwoFrames;
  test::write_file(dir + "/trunc.dump", text.substr(0, text.rfind("0.005")));
  CHECK_THROWS_WITH(read_liggghts_dump(dir + "/trunc.dump"), Catch::Contains("trunc.dump:") && Catch::Contains("truncated"));
  test::write_file(dir + "/norad.dump",
                   "ITEM: TIMESTEP\n1\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n"
                   "ITEM: ATOMS id type x y z\n1 1 0 0 0\n");
  CHECK_THROWS_WITH(read_liggghts_dump(dir + "/norad.dump"), Catch::Contains("norad.dump:9") && Catch::Contains("radius"));
  test::write_file(dir + "/empty.dump", "");
  CHECK_THROWS_AS(read_liggghts_dump(dir + "/empty.dump"), InputError);
  CHECK_THROWS_AS(read_liggghts_dump(dir + "/missing.dump"), IoError);
}
