// Case TOML (solver/case/case_file.cpp) and the resource guards on what parses.
#include "solver/case/case_file.hpp"
#include "solver/core/errors.hpp"
#include "solver/run/setup.hpp"
#include "tests/fuzz/fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const dd::CaseConfig c = dd::load_case_text(text, "fuzz.toml", {});
    (void)dd::estimate_resources(c);
    dd::check_resources(c, dd::ResourceLimits{});
  } catch (const dd::ConfigError&) {
  } catch (const dd::PhysicsError&) {
  }
  return 0;
}
