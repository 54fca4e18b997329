// Calibration file of dem-calibrate (calib/calibrate/config.cpp), with the measurement file it names. The input is
// written to SCRATCH/calibrate/calibration.toml beside links SCRATCH/cases and SCRATCH/paper to the repository's
// data/cases and data/paper, so the relative paths of data/calibrate/*.toml resolve and the parser gets past them.
#include <filesystem>

#include "calib/calibrate/config.hpp"
#include "calib/errors.hpp"
#include "tests/fuzz/fuzz_common.hpp"

namespace {

std::string calibration_path() {
  namespace fs = std::filesystem;
  const fs::path& dir = dd::fuzz::scratch_dir();
  if (!fs::exists(dir / "calibrate")) {
    fs::create_directories(dir / "calibrate");
    fs::create_directory_symlink(fs::path(DD_DATA_DIR) / "cases", dir / "cases");
    fs::create_directory_symlink(fs::path(DD_DATA_DIR) / "paper", dir / "paper");
  }
  return "calibrate/calibration.toml";
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string name = calibration_path();
  const std::string path = dd::fuzz::input_file(data, size, name);
  try {
    const dd::calib::CalibrationConfig c = dd::calib::read_calibration(path);
    for (const dd::calib::CalParameter& p : c.params)
      for (double u : {0.0, 0.5, 1.0}) (void)p.unit(p.value(u));
    (void)c.wave_runs(c.first_points, c.replicate_points);
  } catch (const dd::calib::InputError&) {
  }
  return 0;
}
