// Results table CSV (calib/csv.cpp, calib/results_table.cpp).
#include "fuzz_common.hpp"
#include "errors.hpp"
#include "results_table.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = dd::fuzz::input_file(data, size, "results.csv");
  try {
    (void)dd::calib::read_results_csv(path);
  } catch (const dd::calib::InputError&) {
  }
  return 0;
}
