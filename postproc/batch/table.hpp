#pragma once
/// Result tables: per file and side (CSV, JSON, console) and the aggregate per opening in the form of the paper's
/// Table 2 (mass loss, shear angle, angle of repose: mean, std, n).
#include <string>
#include <vector>

#include "postproc/batch/measure.hpp"

namespace dd::postproc {

/// Mean, sample standard deviation (n - 1; 0 for n = 1) and count of the valid values.
struct Stat {
  double mean = 0, std = 0;
  std::size_t n = 0;
};

struct OpeningAggregate {
  double opening_mm = 0;  ///< NaN rows (unknown opening) aggregate under NaN
  Stat mass_loss_kg;      ///< one value per file that has one
  Stat shear_deg;         ///< one value per valid side
  Stat aor_deg;           ///< one value per valid side (heap_too_small included: it is the arching result)
  Stat surface_deg;       ///< drum / roi mode
};

/// Groups rows by opening (to 0.1 mm).
std::vector<OpeningAggregate> aggregate_by_opening(const std::vector<ResultRow>& rows);

std::string rows_to_csv(const std::vector<ResultRow>& rows);
std::string aggregate_to_csv(const std::vector<OpeningAggregate>& agg);
std::string to_json(const std::vector<ResultRow>& rows, const std::vector<OpeningAggregate>& agg);
/// Short human-readable table for stdout.
std::string to_console(const std::vector<ResultRow>& rows, const std::vector<OpeningAggregate>& agg);

}  // namespace dd::postproc
