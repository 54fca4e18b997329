// Run files (HDF5): dem-angles' reader (postproc/io/run_file.cpp) and dem-sweep collect's summary reader
// (calib/sweep/collect.cpp). libhdf5 itself can crash on damaged metadata; both readers read in a child process first,
// so such an input must come back as a typed error, never crash this process.
#include "calib/errors.hpp"
#include "calib/sweep/collect.hpp"
#include "postproc/errors.hpp"
#include "postproc/io/run_file.hpp"
#include "tests/fuzz/fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = dd::fuzz::input_file(data, size, "run.h5");
  try {
    (void)dd::postproc::read_run_file(path);
    (void)dd::postproc::list_snapshots(path);
  } catch (const dd::postproc::Error&) {
  }
  try {
    (void)dd::calib::read_summary(path);
    (void)dd::calib::read_discharge_rate(path);
  } catch (const dd::calib::RunError&) {
  }
  return 0;
}
