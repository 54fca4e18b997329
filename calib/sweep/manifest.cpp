#include "calib/sweep/manifest.hpp"

#include <filesystem>
#include <set>

#include "calib/errors.hpp"
#include "calib/table/csv.hpp"
#include "solver/core/errors.hpp"
#include "solver/io/safe_file.hpp"

namespace dd::calib {

namespace fs = std::filesystem;

std::string run_file(const std::string& dir, const std::string& id) { return (fs::path(dir) / "runs" / (id + ".h5")).string(); }
std::string fail_file(const std::string& dir, const std::string& id) { return (fs::path(dir) / "runs" / (id + ".failed")).string(); }
std::string log_file(const std::string& dir, const std::string& id) { return (fs::path(dir) / "logs" / (id + ".log")).string(); }

namespace {

Manifest plan_rows_into(const std::string& base_case, const std::vector<PlannedRun>& runs, const std::string& dir,
                        const std::string& what, dd::io::OutputSet* outputs) {
  Manifest m;
  m.dir = dir;
  std::set<std::string> keys, ids;
  for (const auto& r : runs) {
    if (!ids.insert(r.run_id).second) throw InputError(what, "two runs share the id " + r.run_id + " (duplicate parameter sets)");
    for (const auto& kv : r.set) keys.insert(kv.first);
  }
  m.keys.assign(keys.begin(), keys.end());
  CsvTable t;
  t.header = {"index", "run_id", "case"};
  t.header.insert(t.header.end(), m.keys.begin(), m.keys.end());
  for (size_t i = 0; i < runs.size(); ++i) {
    ManifestRow row{static_cast<int>(i), runs[i].run_id, base_case, runs[i].set};
    std::vector<std::string> cells = {std::to_string(i), row.run_id, row.case_path};
    for (const auto& k : m.keys) cells.push_back(row.set.count(k) ? row.set.at(k) : "");
    t.rows.push_back(cells);
    m.rows.push_back(row);
  }
  fs::create_directories(fs::path(dir) / "runs");
  fs::create_directories(fs::path(dir) / "logs");
  write_csv((fs::path(dir) / "manifest.csv").string(), t, outputs);
  return m;
}

}  // namespace

Manifest plan_rows(const std::string& base_case, const std::vector<PlannedRun>& runs, const std::string& dir,
                   const std::string& what) {
  return plan_rows_into(base_case, runs, dir, what, nullptr);
}

Manifest plan(const Design& d, const std::string& dir) {
  dd::io::OutputSet outputs;  // manifest.csv and design.toml together or not at all
  Manifest m = plan_rows_into(d.base_case, expand(d), dir, d.source, &outputs);
  try {
    const std::string design = dd::io::read_input_file(d.source, std::uint64_t{1} << 26, "design file");
    outputs.add((fs::path(dir) / "design.toml").string(), design);
    outputs.commit();
  } catch (const dd::ConfigError& e) {  // the design is no regular file (a read or write failure stays dd::IoError)
    throw InputError(d.source, e.what());
  }
  return m;
}

Manifest read_manifest(const std::string& dir) {
  const std::string path = (fs::path(dir) / "manifest.csv").string();
  if (!fs::exists(path)) throw InputError(path, "no manifest (run `dem-sweep plan DESIGN --out DIR` first)");
  const CsvTable t = read_csv(path);
  if (t.header.size() < 3 || t.header[0] != "index" || t.header[1] != "run_id" || t.header[2] != "case")
    throw InputError(path, "header must start with index,run_id,case");
  Manifest m;
  m.dir = dir;
  m.keys.assign(t.header.begin() + 3, t.header.end());
  for (size_t r = 0; r < t.rows.size(); ++r) {
    ManifestRow row;
    if (t.rows[r][0] != std::to_string(r))
      throw InputError(path, "line " + std::to_string(r + 2) + ": index out of order");
    row.run_id = t.rows[r][1];
    row.index = static_cast<int>(r);
    row.case_path = t.rows[r][2];
    for (size_t k = 0; k < m.keys.size(); ++k)
      if (!t.rows[r][k + 3].empty()) row.set[m.keys[k]] = t.rows[r][k + 3];
    m.rows.push_back(row);
  }
  return m;
}

}  // namespace dd::calib
