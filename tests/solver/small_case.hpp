#pragma once
/// The scaled-down case (data/cases/small.toml) with overrides, and an in-process run of it without a progress
/// line: shared by the solver tests that run whole draw-down tests.
#include <string>
#include <vector>

#include "solver/case/case_file.hpp"
#include "solver/run/drawdown_run.hpp"

namespace dd::test {

inline CaseConfig small_case(const std::vector<std::string>& overrides) {
  return load_case(std::string(DD_SOURCE_DIR) + "/data/cases/small.toml", overrides);
}

inline RunResult run_quiet(const CaseConfig& c, int threads = 2) {
  RunOptions o;
  o.threads = threads;
  o.progress = false;
  return run_drawdown(c, o);
}

}  // namespace dd::test
