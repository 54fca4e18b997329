#include "calib/sweep/bounds_sweep.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <limits>

#include "calib/errors.hpp"
#include "calib/sweep/collect.hpp"
#include "calib/sweep/manifest.hpp"

namespace dd::calib {

namespace fs = std::filesystem;

namespace {

bool ends_with_leaf(const std::string& key, const std::string& leaf) {
  return key == leaf || (key.size() > leaf.size() && key.compare(key.size() - leaf.size() - 1, std::string::npos, "." + leaf) == 0);
}

const Axis* find_axis(const Design& d, const std::string& leaf) {
  for (const auto& a : d.axes)
    if (ends_with_leaf(a.key, leaf)) return &a;
  return nullptr;
}

std::pair<double, double> axis_span(const Axis& a) {
  if (a.is_range) return {a.lo, a.hi};
  if (a.values.empty()) return {0, 0};
  const auto [lo, hi] = std::minmax_element(a.values.begin(), a.values.end());
  return {*lo, *hi};
}

}  // namespace

Field design_field(const Design& d) {
  const Axis* x = find_axis(d, "friction_pp");
  const Axis* y = find_axis(d, "rolling_friction");
  if (!x || !y || !x->same_as.empty() || !y->same_as.empty())
    throw InputError(d.source, "CED bounds need axes on friction_pp and rolling_friction (values or range)");
  Field f;
  std::tie(f.x0, f.x1) = axis_span(*x);
  std::tie(f.y0, f.y1) = axis_span(*y);
  if (!(f.x1 > f.x0) || !(f.y1 > f.y0))
    throw InputError(d.source, "the friction_pp and rolling_friction axes need at least two distinct values each");
  return f;
}

BoundsResult run_ced_bounds(const Design& d, const BoundsOptions& o) {
  BoundsResult res;
  res.field = design_field(d);
  const Axis* x_axis = find_axis(d, "friction_pp");
  const Axis* y_axis = find_axis(d, "rolling_friction");
  const Axis* ced_axis = find_axis(d, "ced_j_m3");
  const Axis* slot_axis = find_axis(d, "slot_width_m");
  const std::string ced_key = ced_axis ? ced_axis->key : "contact.ced_j_m3";
  const std::string slot_key = slot_axis ? slot_axis->key : "apparatus.slot_width_m";
  res.wide_openings = o.wide_openings;
  if (res.wide_openings.empty() && slot_axis && !slot_axis->is_range) res.wide_openings = slot_axis->values;
  if (res.wide_openings.empty()) throw InputError(d.source, "no openings: give openings = [...] or --wide");
  // Fixed keys: one-valued grid axes other than the four searched ones; tied axes follow their source.
  Assignment fixed;
  std::vector<const Axis*> tied;
  for (const auto& a : d.axes) {
    if (&a == x_axis || &a == y_axis || &a == ced_axis || &a == slot_axis) continue;
    if (!a.same_as.empty()) {
      tied.push_back(&a);
    } else if (!a.is_range && a.values.size() == 1) {
      fixed[a.key] = value_text(a.values[0]);
    } else {
      throw InputError(d.source, "axis '" + a.key + "' varies; CED bounds hold every axis but mu_pp, mu_r, CED and "
                                 "the opening fixed (give it one value)");
    }
  }
  Manifest m;  // in-memory rows for run_row; the record of the search is DIR/bounds.csv
  m.dir = o.dir;
  fs::create_directories(fs::path(o.dir) / "runs");
  fs::create_directories(fs::path(o.dir) / "logs");
  const std::string log_path = (fs::path(o.dir) / "bounds.csv").string();
  // The log is opened at its first row, so a search refused before any run leaves no file; every row is flushed
  // and checked (a full disk stops the search with an error instead of a log that silently lacks rows).
  std::ofstream log;
  auto log_row = [&](const std::string& text) {
    if (!log.is_open()) {
      const bool new_log = !fs::exists(log_path);
      log.open(log_path, std::ios::app);
      if (!log) throw dd::IoError("cannot write " + log_path);
      if (new_log)
        log << "run_id,friction_pp,rolling_friction,ced_j_m3,slot_width_m,status,flow_state,mass_loss_kg,cached\n";
    }
    log << text << std::flush;
    if (!log) throw dd::IoError(log_path + ": write failed (disk full?)");
  };

  auto flows = [&](double mu_pp, double mu_r, double ced, double slot) {
    Assignment a = fixed;
    a[x_axis->key] = value_text(mu_pp);
    a[y_axis->key] = value_text(mu_r);
    a[ced_key] = value_text(ced);
    a[slot_key] = value_text(slot);
    for (const Axis* t : tied) {
      if (!a.count(t->same_as)) throw InputError(d.source, "axis '" + t->key + "': same_as '" + t->same_as + "' is not set");
      a[t->key] = a.at(t->same_as);
    }
    ManifestRow row{0, run_id_of(a), d.base_case, a};
    const std::string h5 = run_file(o.dir, row.run_id);
    const bool cached = run_file_usable(h5);
    if (!cached) {
      ++res.solver_runs;
      const RowOutcome out = run_row(m, row, o.run);
      if (out != RowOutcome::ok && out != RowOutcome::unstable && out != RowOutcome::skipped)
        throw RunError("bounds: run " + row.run_id + " failed (see " + log_file(o.dir, row.run_id) + ")");
    }
    const RunSummary s = read_summary(h5);
    std::ostringstream line;
    line << row.run_id << ',' << a.at(x_axis->key) << ',' << a.at(y_axis->key) << ',' << a.at(ced_key) << ','
         << a.at(slot_key) << ',' << s.status << ',' << s.flow_state << ',' << s.mass_loss_kg << ',' << (cached ? 1 : 0)
         << '\n';
    log_row(line.str());
    if (s.status != "ok")
      throw RunError("bounds: run " + row.run_id + " (" + h5 + ") is " + s.status + ": " + s.message);
    return s.flow_state == "flow";
  };
  CedBoundsOptions co;
  co.field = res.field;
  co.wide_openings = res.wide_openings;
  co.ced_min_j_m3 = o.ced_min_j_m3;
  co.ced_max_j_m3 = o.ced_max_j_m3;
  co.rel_tol = o.rel_tol;
  res.bounds = find_ced_bounds(flows, co);
  return res;
}

}  // namespace dd::calib
