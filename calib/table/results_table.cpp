#include "calib/table/results_table.hpp"

#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>

#include "calib/errors.hpp"
#include "calib/table/csv.hpp"

namespace dd::calib {

RunStatus parse_status(const std::string& s, const std::string& file) {
  if (s == "ok") return RunStatus::ok;
  if (s == "unstable") return RunStatus::unstable;
  if (s == "failed") return RunStatus::failed;
  throw InputError(file, "status '" + s + "' is not one of ok|unstable|failed");
}

const char* to_string(RunStatus s) {
  switch (s) {
    case RunStatus::ok: return "ok";
    case RunStatus::unstable: return "unstable";
    default: return "failed";
  }
}

const std::vector<std::string>& results_columns() {
  static const std::vector<std::string> cols = {
      "run_id", "status", "slot_width_m", "friction_pp", "rolling_friction", "ced_j_m3", "aed_j_m3",
      "mass_loss_kg", "shear_angle_left_deg", "shear_angle_right_deg", "aor_left_deg", "aor_right_deg",
      "flow_state", "message"};
  return cols;
}

namespace {

double to_double(const std::string& s, const std::string& file, size_t line, const std::string& col) {
  if (s.empty() || s == "nan" || s == "NaN" || s == "n/a") return std::numeric_limits<double>::quiet_NaN();
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0')
    throw InputError(file, "line " + std::to_string(line) + ", column " + col + ": '" + s + "' is not a number");
  if (std::isinf(v))  // no observable or parameter is infinite: a broken run or table, refused before any fit
    throw InputError(file, "line " + std::to_string(line) + ", column " + col + ": '" + s + "' is not a finite number");
  return v;
}

std::string fmt(double v) {
  if (std::isnan(v)) return "nan";
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

}  // namespace

std::vector<RunRecord> read_results_csv(const std::string& path) {
  const CsvTable t = read_csv(path);
  std::vector<int> idx;
  for (const auto& c : results_columns()) {
    const int i = t.column(c);
    if (i < 0) throw InputError(path, "missing column '" + c + "'");
    idx.push_back(i);
  }
  const int flags_col = t.column("angle_flags");
  const int rate_col = t.column("flow_rate_kg_s");
  std::vector<RunRecord> out;
  for (size_t r = 0; r < t.rows.size(); ++r) {
    const auto& row = t.rows[r];
    const size_t line = r + 2;
    auto num = [&](int k) { return to_double(row[idx[k]], path, line, results_columns()[k]); };
    RunRecord rec;
    rec.run_id = row[idx[0]];
    rec.status = parse_status(row[idx[1]], path + " line " + std::to_string(line));
    rec.slot_width_m = num(2);
    rec.friction_pp = num(3);
    rec.rolling_friction = num(4);
    rec.ced_j_m3 = num(5);
    rec.aed_j_m3 = num(6);
    rec.mass_loss_kg = num(7);
    rec.shear_angle_left_deg = num(8);
    rec.shear_angle_right_deg = num(9);
    rec.aor_left_deg = num(10);
    rec.aor_right_deg = num(11);
    const std::string& fs = row[idx[12]];
    if (fs == "arching") rec.arching = true;
    else if (fs == "flow" || fs.empty()) rec.arching = false;
    else throw InputError(path, "line " + std::to_string(line) + ": flow_state '" + fs + "' is not flow|arching");
    rec.message = row[idx[13]];
    if (flags_col >= 0) rec.angle_flags = row[flags_col];
    if (rate_col >= 0) rec.flow_rate_kg_s = to_double(row[rate_col], path, line, "flow_rate_kg_s");
    out.push_back(rec);
  }
  return out;
}

void write_results_csv(const std::string& path, const std::vector<RunRecord>& rows, dd::io::OutputSet* outputs) {
  CsvTable t;
  t.header = results_columns();
  t.header.push_back("angle_flags");
  t.header.push_back("flow_rate_kg_s");
  for (const auto& r : rows) {
    t.rows.push_back({r.run_id, to_string(r.status), fmt(r.slot_width_m), fmt(r.friction_pp),
                      fmt(r.rolling_friction), fmt(r.ced_j_m3), fmt(r.aed_j_m3), fmt(r.mass_loss_kg),
                      fmt(r.shear_angle_left_deg), fmt(r.shear_angle_right_deg), fmt(r.aor_left_deg),
                      fmt(r.aor_right_deg), r.arching ? "arching" : "flow", r.message, r.angle_flags,
                      fmt(r.flow_rate_kg_s)});
  }
  write_csv(path, t, outputs);
}

double mean_of_sides(double left, double right) {
  if (std::isnan(left)) return right;
  if (std::isnan(right)) return left;
  return 0.5 * (left + right);
}

}  // namespace dd::calib
