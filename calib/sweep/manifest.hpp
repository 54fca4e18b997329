#pragma once
/// DIR/manifest.csv of a planned sweep: columns index, run_id, case, then one column per case key (sorted).
#include <string>
#include <vector>

#include "calib/sweep/design.hpp"

namespace dd::calib {

struct ManifestRow {
  int index = 0;
  std::string run_id;
  std::string case_path;
  Assignment set;
};

struct Manifest {
  std::string dir;
  std::vector<std::string> keys;
  std::vector<ManifestRow> rows;
};

/// Plans the design into DIR (created): manifest.csv and a copy design.toml. Throws InputError on duplicate ids.
Manifest plan(const Design& d, const std::string& dir);
/// Plans an explicit list of runs (each an assignment of case keys) on one base case into DIR: manifest.csv only.
/// Used by dem-diagnose for runs at fitted points. Throws InputError (`what` names the caller) on duplicate ids.
Manifest plan_rows(const std::string& base_case, const std::vector<PlannedRun>& runs, const std::string& dir,
                   const std::string& what);
Manifest read_manifest(const std::string& dir);

/// DIR/runs/<id>.h5 and friends.
std::string run_file(const std::string& dir, const std::string& id);
std::string fail_file(const std::string& dir, const std::string& id);  ///< marker of a failed run
std::string log_file(const std::string& dir, const std::string& id);

}  // namespace dd::calib
