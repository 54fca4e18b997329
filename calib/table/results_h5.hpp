#pragma once
/// DIR/results.h5: the results table in HDF5, one 1-D dataset per column of results.csv (same names, same row
/// order): numbers float64[N] (NaN = n/a), text (run_id, status, flow_state, message, angle_flags) variable-length
/// UTF-8 strings [N]. Root attrs: format = "drawdown-dem-results", format_version = 1, columns (comma-separated
/// column order). Read with h5py: `f["mass_loss_kg"][:]`, `f["status"].asstr()[:]`.
#include <string>
#include <vector>

#include "calib/table/results_table.hpp"

namespace dd::io {
class OutputSet;
}

namespace dd::calib {

/// Writes `path` (built in memory, written via path.part with every write checked, renamed when complete); with
/// `outputs`, only stages it there. Throws dd::IoError naming the file on failure.
void write_results_h5(const std::string& path, const std::vector<RunRecord>& rows,
                      dd::io::OutputSet* outputs = nullptr);

}  // namespace dd::calib
