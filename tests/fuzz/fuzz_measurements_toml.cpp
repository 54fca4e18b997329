// Measurement TOML of dem-iso (calib/table/measurements.cpp).
#include "calib/errors.hpp"
#include "calib/table/measurements.hpp"
#include "tests/fuzz/fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = dd::fuzz::input_file(data, size, "measurements.toml");
  try {
    (void)dd::calib::read_measurements(path);
  } catch (const dd::calib::InputError&) {
  }
  return 0;
}
