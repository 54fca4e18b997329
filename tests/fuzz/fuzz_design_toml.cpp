// Design TOML of dem-sweep (calib/sweep/design.cpp): the calibration's sweep definition, expanded as `plan` does.
#include "calib/errors.hpp"
#include "calib/sweep/design.hpp"
#include "tests/fuzz/fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = dd::fuzz::input_file(data, size, "design.toml");
  try {
    const dd::calib::Design d = dd::calib::read_design(path);
    if (dd::calib::expand(d).size() > 100000) return 0;
  } catch (const dd::calib::InputError&) {
  }
  return 0;
}
