#include "calib/sweep/collect.hpp"


#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>

#include "calib/errors.hpp"
#include "calib/table/angles_bridge.hpp"
#include "calib/table/results_h5.hpp"
#include "solver/core/errors.hpp"
#include "solver/io/h5.hpp"
#include "solver/io/safe_file.hpp"

namespace dd::calib {

namespace fs = std::filesystem;

namespace {

/// Value of the assignment whose key ends in `.leaf` (or is `leaf`); NaN if none.
double leaf_value(const Assignment& a, const std::string& leaf) {
  for (const auto& [k, v] : a) {
    if (k == leaf || (k.size() > leaf.size() && k.compare(k.size() - leaf.size() - 1, std::string::npos, "." + leaf) == 0))
      return std::strtod(v.c_str(), nullptr);
  }
  return std::numeric_limits<double>::quiet_NaN();
}

/// libhdf5 can crash on damaged metadata: a read of a run file runs once in a child process first, so a damaged
/// file is a RunError naming it instead of a crash of the whole collect.
void check_survives(const std::string& path, const std::function<void()>& read) {
  if (!dd::io::survives_in_child(read))
    throw RunError(path + ": run file is damaged (the HDF5 library crashed reading it)");
}

RunSummary read_summary_in_process(const std::string& path);
double read_discharge_rate_in_process(const std::string& path);

}  // namespace

RunSummary read_summary(const std::string& path) {
  check_survives(path, [&] { (void)read_summary_in_process(path); });
  return read_summary_in_process(path);
}

double read_discharge_rate(const std::string& path) {
  check_survives(path, [&] { (void)read_discharge_rate_in_process(path); });
  return read_discharge_rate_in_process(path);
}

bool run_file_usable(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return false;
  try {
    (void)read_summary(path);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

namespace {

RunSummary read_summary_in_process(const std::string& path) {
  // The solver's own HDF5 helpers: one reader of its file format, strings in the encoding it writes.
  RunSummary s;
  try {
    auto f = h5::open_file(path);
    if (!h5::exists(f, "summary")) throw RunError(path + ": no /summary group");
    auto g = h5::open_group(f, "summary");
    if (h5::has_attr(g, "status")) s.status = h5::read_attr_string(g, "status");
    if (h5::has_attr(g, "message")) s.message = h5::read_attr_string(g, "message");
    if (!h5::has_attr(g, "mass_loss_kg")) throw RunError(path + ": /summary lacks mass_loss_kg");
    s.mass_loss_kg = h5::read_attr_double(g, "mass_loss_kg");
    if (!h5::has_attr(g, "flow_state")) throw RunError(path + ": /summary lacks flow_state");
    s.flow_state = h5::read_attr_string(g, "flow_state");
  } catch (const dd::IoError& e) {
    const std::string what = e.what();
    throw RunError(what.rfind(path, 0) == 0 ? what : path + ": " + what);
  }
  return s;
}

}  // namespace

double discharge_rate_kg_s(const std::vector<double>& t, const std::vector<double>& m, double t_open) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  if (t.size() != m.size() || t.size() < 2) return nan;
  size_t i0 = 0;
  while (i0 < t.size() && t[i0] < t_open) ++i0;
  if (i0 + 1 >= t.size()) return nan;
  const double m0 = m[i0], total = m0 - m.back();
  if (!(total > 0)) return nan;
  // First time the loss reaches `level` (the loss need not be monotonic: particles bounce).
  auto crossing = [&](double level) {
    for (size_t i = i0 + 1; i < t.size(); ++i) {
      const double a = m0 - m[i - 1], b = m0 - m[i];
      if (b >= level) return b > a ? t[i - 1] + (level - a) / (b - a) * (t[i] - t[i - 1]) : t[i];
    }
    return nan;
  };
  const double t20 = crossing(0.2 * total), t80 = crossing(0.8 * total);
  if (!(t80 > t20)) return nan;
  return 0.6 * total / (t80 - t20);
}

namespace {

double read_discharge_rate_in_process(const std::string& path) {
  try {
    auto f = h5::open_file(path);
    if (!h5::exists(f, "loadcell") || !h5::exists(f, "metadata")) return std::numeric_limits<double>::quiet_NaN();
    auto md = h5::open_group(f, "metadata");
    if (!h5::has_attr(md, "flap_open_time_s")) return std::numeric_limits<double>::quiet_NaN();
    const double t_open = h5::read_attr_double(md, "flap_open_time_s");
    auto lc = h5::open_group(f, "loadcell");
    return discharge_rate_kg_s(h5::read_doubles(lc, "time_s"), h5::read_doubles(lc, "mass_upper_kg"), t_open);
  } catch (const dd::IoError& e) {
    const std::string what = e.what();
    throw RunError(what.rfind(path, 0) == 0 ? what : path + ": " + what);
  }
}

}  // namespace

std::vector<RunRecord> collect(const Manifest& m, const AngleOptions& angles) {
  std::vector<RunRecord> out;
  for (const auto& row : m.rows) {
    RunRecord r;
    r.run_id = row.run_id;
    r.slot_width_m = leaf_value(row.set, "slot_width_m");
    r.friction_pp = leaf_value(row.set, "friction_pp");
    r.rolling_friction = leaf_value(row.set, "rolling_friction");
    r.ced_j_m3 = leaf_value(row.set, "ced_j_m3");
    r.aed_j_m3 = leaf_value(row.set, "aed_j_m3");
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();
    r.mass_loss_kg = r.shear_angle_left_deg = r.shear_angle_right_deg = r.aor_left_deg = r.aor_right_deg = nan;
    const std::string h5 = run_file(m.dir, row.run_id);
    if (!fs::exists(h5)) {
      r.status = RunStatus::failed;
      std::ifstream fail(fail_file(m.dir, row.run_id));
      std::getline(fail, r.message);
      if (r.message.empty()) r.message = "not run";
      out.push_back(r);
      continue;
    }
    try {
      const RunSummary s = read_summary(h5);
      r.status = parse_status(s.status, h5);
      r.message = s.message;
      r.mass_loss_kg = s.mass_loss_kg;
      r.arching = s.flow_state == "arching";
      r.flow_rate_kg_s = read_discharge_rate(h5);
    } catch (const std::exception& e) {
      r.status = RunStatus::failed;
      r.message = e.what();
      out.push_back(r);
      continue;
    }
    // Angles of ok runs (unstable ones are masked by dem-iso anyway); a run file without a measurable snapshot
    // keeps its status and mass loss, with NaN angles and the reason in the message.
    if (r.status == RunStatus::ok) {
      try {
        const AngleResult a = measure_angles(h5, angles);
        r.shear_angle_left_deg = a.shear_angle_left_deg;
        r.shear_angle_right_deg = a.shear_angle_right_deg;
        r.aor_left_deg = a.aor_left_deg;
        r.aor_right_deg = a.aor_right_deg;
        r.angle_flags = a.flags;
      } catch (const std::exception& e) {
        r.message += (r.message.empty() ? "" : "; ") + std::string(e.what());
      }
    }
    out.push_back(r);
  }
  return out;
}

std::vector<RunRecord> collect_to_csv(const Manifest& m, const AngleOptions& angles) {
  auto rows = collect(m, angles);
  dd::io::OutputSet outputs;  // results.csv and results.h5 together or not at all
  write_results_csv((fs::path(m.dir) / "results.csv").string(), rows, &outputs);
  write_results_h5((fs::path(m.dir) / "results.h5").string(), rows, &outputs);
  outputs.commit();
  return rows;
}

}  // namespace dd::calib
