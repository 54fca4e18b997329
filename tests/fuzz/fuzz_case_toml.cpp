// Case TOML (solver/case/case_file.cpp) and the resource guards on what parses.
#include "fuzz_common.hpp"
#include "case/case_file.hpp"
#include "core/errors.hpp"
#include "run/setup.hpp"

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
