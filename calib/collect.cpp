#include "collect.hpp"

#include <hdf5.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>

#include "angles_bridge.hpp"
#include "errors.hpp"
#include "results_h5.hpp"

namespace dd::calib {

namespace fs = std::filesystem;

namespace {

/// Reads a string attribute (fixed or variable length); empty optional if absent.
bool read_string_attr(hid_t obj, const char* name, std::string& out) {
  if (H5Aexists(obj, name) <= 0) return false;
  const hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  const hid_t t = H5Aget_type(a);
  bool ok = H5Tget_class(t) == H5T_STRING;
  if (ok && H5Tis_variable_str(t) > 0) {
    char* s = nullptr;
    const hid_t mt = H5Tcopy(H5T_C_S1);
    H5Tset_size(mt, H5T_VARIABLE);
    H5Tset_cset(mt, H5Tget_cset(t));  // dem-run writes UTF-8; HDF5 does not convert between ASCII and UTF-8
    ok = H5Aread(a, mt, &s) >= 0 && s;
    if (ok) out = s;
    if (s) H5free_memory(s);
    H5Tclose(mt);
  } else if (ok) {
    const size_t n = H5Tget_size(t);
    std::string buf(n, '\0');
    const hid_t mt = H5Tcopy(H5T_C_S1);
    H5Tset_size(mt, n);
    H5Tset_cset(mt, H5Tget_cset(t));
    ok = H5Aread(a, mt, buf.data()) >= 0;
    H5Tclose(mt);
    out = buf.substr(0, buf.find('\0'));
  }
  H5Tclose(t);
  H5Aclose(a);
  return ok;
}

bool read_double_attr(hid_t obj, const char* name, double& out) {
  if (H5Aexists(obj, name) <= 0) return false;
  const hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  const bool ok = H5Aread(a, H5T_NATIVE_DOUBLE, &out) >= 0;
  H5Aclose(a);
  return ok;
}

/// Value of the assignment whose key ends in `.leaf` (or is `leaf`); NaN if none.
double leaf_value(const Assignment& a, const std::string& leaf) {
  for (const auto& [k, v] : a) {
    if (k == leaf || (k.size() > leaf.size() && k.compare(k.size() - leaf.size() - 1, std::string::npos, "." + leaf) == 0))
      return std::strtod(v.c_str(), nullptr);
  }
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

RunSummary read_summary(const std::string& path) {
  H5E_auto2_t old_fn;
  void* old_data;
  H5Eget_auto2(H5E_DEFAULT, &old_fn, &old_data);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors become exceptions, not stderr dumps
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  RunSummary s;
  std::string err;
  if (f < 0) {
    err = "cannot open run file";
  } else {
    const hid_t g = H5Lexists(f, "summary", H5P_DEFAULT) > 0 ? H5Gopen2(f, "summary", H5P_DEFAULT) : -1;
    if (g < 0) {
      err = "no /summary group";
    } else {
      read_string_attr(g, "status", s.status);
      read_string_attr(g, "message", s.message);
      if (!read_double_attr(g, "mass_loss_kg", s.mass_loss_kg)) err = "/summary lacks mass_loss_kg";
      else if (!read_string_attr(g, "flow_state", s.flow_state)) err = "/summary lacks flow_state";
      H5Gclose(g);
    }
    H5Fclose(f);
  }
  H5Eset_auto2(H5E_DEFAULT, old_fn, old_data);
  if (!err.empty()) throw RunError(path + ": " + err);
  return s;
}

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
  write_results_csv((fs::path(m.dir) / "results.csv").string(), rows);
  write_results_h5((fs::path(m.dir) / "results.h5").string(), rows);
  return rows;
}

}  // namespace dd::calib
