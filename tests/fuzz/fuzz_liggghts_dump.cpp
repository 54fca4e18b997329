// LIGGGHTS dumps: the dem-angles reader (postproc/io/liggghts_dump.cpp) and the importer's (solver/io/
// liggghts_import.cpp, both column sets), and the importer's mass file reader on the same bytes.
#include "postproc/errors.hpp"
#include "postproc/io/liggghts_dump.hpp"
#include "solver/core/errors.hpp"
#include "solver/io/liggghts_import.hpp"
#include "tests/fuzz/fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = dd::fuzz::input_file(data, size, "frame.dump");
  try {
    (void)dd::postproc::read_liggghts_dump(path);
  } catch (const dd::postproc::Error&) {
  }
  for (auto cols : {dd::io::DumpColumns::kMotion, dd::io::DumpColumns::kPositions}) {
    try {
      (void)dd::io::read_dump_custom(path, cols);
    } catch (const dd::ConfigError&) {
    } catch (const dd::IoError&) {
    }
  }
  try {
    (void)dd::io::read_mass_file(path);
  } catch (const dd::ConfigError&) {
  } catch (const dd::IoError&) {
  }
  return 0;
}
