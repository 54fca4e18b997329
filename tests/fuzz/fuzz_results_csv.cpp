// Results table CSV (calib/table/csv.cpp, calib/table/results_table.cpp).
#include "calib/errors.hpp"
#include "calib/table/results_table.hpp"
#include "tests/fuzz/fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = dd::fuzz::input_file(data, size, "results.csv");
  try {
    (void)dd::calib::read_results_csv(path);
  } catch (const dd::calib::InputError&) {
  }
  return 0;
}
