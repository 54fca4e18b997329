#include "calib/surface/iso.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "calib/errors.hpp"

namespace dd::calib {

const char* to_string(OverlapVerdict v) {
  switch (v) {
    case OverlapVerdict::empty: return "empty";
    case OverlapVerdict::unique: return "unique";
    default: return "ambiguous";
  }
}

double observable_value(const RunRecord& r, Observable o) {
  switch (o) {
    case Observable::mass_loss: return r.mass_loss_kg;
    case Observable::shear_angle: return mean_of_sides(r.shear_angle_left_deg, r.shear_angle_right_deg);
    case Observable::flow_rate: return r.flow_rate_kg_s;
    default: return mean_of_sides(r.aor_left_deg, r.aor_right_deg);
  }
}

namespace {

constexpr double kRelMatch = 1e-6;  ///< relative tolerance for equal CED, AED and opening values
bool same(double a, double b) { return std::abs(a - b) <= kRelMatch * std::max({1.0, std::abs(a), std::abs(b)}); }
/// Grouping key match: NaN (a parameter that was not swept, e.g. AED left at the case's default) equals NaN.
bool same_key(double a, double b) { return (std::isnan(a) && std::isnan(b)) || same(a, b); }

Field bounding_field(const std::vector<RunRecord>& runs) {
  Field f{std::numeric_limits<double>::max(), -std::numeric_limits<double>::max(),
          std::numeric_limits<double>::max(), -std::numeric_limits<double>::max()};
  for (const auto& r : runs) {
    f.x0 = std::min(f.x0, r.friction_pp);
    f.x1 = std::max(f.x1, r.friction_pp);
    f.y0 = std::min(f.y0, r.rolling_friction);
    f.y1 = std::max(f.y1, r.rolling_friction);
  }
  if (!(f.x1 > f.x0) || !(f.y1 > f.y0))
    throw InputError("", "the runs span no area in mu_pp x mu_r (need at least two values of each)");
  return f;
}

std::string fmt(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

ResponseResult fit_response(const std::vector<const RunRecord*>& ok, const Target& t, double slot,
                            const Field& f, const IsoOptions& o) {
  ResponseResult rr;
  rr.slot_width_m = slot;
  rr.target = t;
  std::vector<Sample> s;
  for (const RunRecord* r : ok) {
    const double v = observable_value(*r, t.observable);
    if (std::isnan(v)) ++rr.n_nan;
    else s.push_back({r->friction_pp, r->rolling_friction, v});
  }
  if (s.empty()) return rr;
  rr.has_data = true;
  const auto surf = fit_surface(s, f, o.kind, o.smoothing);
  const auto merged = merge_duplicates(s, f);
  rr.surface = surf->name();
  rr.n_points = merged.size();
  const auto e = rbf_loo_residuals(merged, f, o.smoothing);
  rr.loo_rms = rr.loo_max = e.empty() ? std::numeric_limits<double>::quiet_NaN() : 0.0;
  for (double a : e) {
    rr.loo_rms += a * a / e.size();
    rr.loo_max = std::max(rr.loo_max, std::abs(a));
  }
  if (!e.empty()) rr.loo_rms = std::sqrt(rr.loo_rms);
  rr.raster = rasterize(f, o.nx, o.ny, *surf);
  rr.band = band_mask(rr.raster, t.mean, t.half_width);
  rr.band_area = count(rr.band) * rr.raster.cell_area();
  return rr;
}

ArchingResult fit_arching(const std::vector<const RunRecord*>& ok, const OpeningMeasurement& om, const Field& f,
                          const IsoOptions& o) {
  ArchingResult a;
  a.slot_width_m = om.slot_width_m;
  a.arched_in_experiment = om.arched;
  a.constraint = om.arched || o.flow_constraint;
  std::vector<Sample> s;
  for (const RunRecord* r : ok) s.push_back({r->friction_pp, r->rolling_friction, r->arching ? 1.0 : 0.0});
  if (s.empty()) return a;
  a.has_data = true;
  const auto surf = fit_surface(s, f, o.kind, o.smoothing);
  a.surface = surf->name();
  a.probability = rasterize(f, o.nx, o.ny, *surf);
  a.region = threshold_mask(a.probability, 0.5, om.arched);
  a.region_area = count(a.region) * a.probability.cell_area();
  return a;
}

BestPoint find_best(const CedResult& c, const Mask& flow_ok, bool restricted) {
  BestPoint b;
  const Raster* any = nullptr;
  for (const auto& r : c.responses)
    if (r.has_data && r.target.use) any = &r.raster;
  if (!any) return b;
  double best = std::numeric_limits<double>::infinity();
  size_t best_k = 0;
  for (size_t k = 0; k < any->v.size(); ++k) {
    if (restricted && !flow_ok[k]) continue;
    double sum = 0;
    int n = 0;
    for (const auto& r : c.responses) {
      if (!r.has_data || !r.target.use) continue;
      const double e = (r.raster.v[k] - r.target.mean) / std::abs(r.target.mean);
      sum += e * e;
      ++n;
    }
    const double rms = std::sqrt(sum / n);
    if (rms < best) {
      best = rms;
      best_k = k;
    }
  }
  if (!std::isfinite(best)) return b;
  b.found = true;
  b.restricted_to_flow_state = restricted;
  b.friction_pp = any->x(int(best_k % any->nx));
  b.rolling_friction = any->y(int(best_k / any->nx));
  b.rms_rel_error = best;
  b.in_overlap = c.overlap[best_k];
  for (const auto& r : c.responses) {
    if (!r.has_data || !r.target.use) continue;
    const double sim = r.raster.v[best_k];
    b.errors.push_back({std::string(key_of(r.target.observable)) + "@" + fmt(r.slot_width_m), sim, r.target.mean,
                        (sim - r.target.mean) / std::abs(r.target.mean)});
  }
  return b;
}

CedResult analyse_one(const std::vector<const RunRecord*>& rows, const Measurements& m, const Field& f,
                      const IsoOptions& o) {
  CedResult c;
  c.ced_j_m3 = rows.front()->ced_j_m3;
  c.aed_j_m3 = rows.front()->aed_j_m3;
  c.n_runs = rows.size();
  for (const RunRecord* r : rows) {
    if (r->status == RunStatus::ok) ++c.n_ok;
    else {
      (r->status == RunStatus::unstable ? c.n_unstable : c.n_failed)++;
      c.masked_ids.push_back(r->run_id);
    }
  }
  Raster grid = rasterize(f, o.nx, o.ny, [](double, double) { return 0.0; });
  c.overlap = all_mask(grid);
  Mask flow_ok = all_mask(grid);
  bool any_flow_constraint = false;
  for (const auto& om : m.openings) {
    std::vector<const RunRecord*> ok;
    for (const RunRecord* r : rows)
      if (r->status == RunStatus::ok && same(r->slot_width_m, om.slot_width_m)) ok.push_back(r);
    if (ok.empty()) {
      c.warnings.push_back("no ok run at opening " + fmt(om.slot_width_m) + " m: opening not constrained");
      continue;
    }
    for (const auto& t : om.targets) {
      auto rr = fit_response(ok, t, om.slot_width_m, f, o);
      if (!rr.has_data && t.use)
        c.warnings.push_back(std::string("no finite ") + key_of(t.observable) + " at opening " +
                             fmt(om.slot_width_m) + " m: not constrained");
      if (rr.has_data && t.use) c.overlap = mask_and(c.overlap, rr.band);
      c.responses.push_back(std::move(rr));
    }
    auto a = fit_arching(ok, om, f, o);
    if (a.has_data && a.constraint) {
      c.overlap = mask_and(c.overlap, a.region);
      flow_ok = mask_and(flow_ok, a.region);
      any_flow_constraint = true;
    }
    c.arching.push_back(std::move(a));
  }
  c.overlap_area = count(c.overlap) * grid.cell_area();
  c.overlap_fraction = c.overlap_area / f.area();
  c.parts = label_components(c.overlap, o.nx, o.ny, o.connectivity);
  c.verdict = c.parts == 0 ? OverlapVerdict::empty : c.parts == 1 ? OverlapVerdict::unique : OverlapVerdict::ambiguous;
  const bool restricted = any_flow_constraint && count(flow_ok) > 0;
  if (any_flow_constraint && !restricted)
    c.warnings.push_back("no cell satisfies the arching/flow constraints; best point searched over the field");
  c.best = find_best(c, flow_ok, restricted);
  return c;
}

}  // namespace

IsoResult analyse(const std::vector<RunRecord>& runs, const Measurements& m, const IsoOptions& o) {
  if (runs.empty()) throw InputError("", "results table has no rows");
  IsoResult res;
  res.options = o;
  res.measurements = m;
  res.field = o.field ? *o.field : bounding_field(runs);
  for (const auto& om : m.openings) {
    const bool found = std::any_of(runs.begin(), runs.end(), [&](const RunRecord& r) {
      return same(r.slot_width_m, om.slot_width_m);
    });
    if (!found) throw InputError("", "no run at measured opening slot_width_m = " + fmt(om.slot_width_m));
  }
  std::vector<std::vector<const RunRecord*>> groups;
  for (const auto& r : runs) {
    auto g = std::find_if(groups.begin(), groups.end(), [&](const auto& grp) {
      return same_key(grp.front()->ced_j_m3, r.ced_j_m3) && same_key(grp.front()->aed_j_m3, r.aed_j_m3);
    });
    if (g == groups.end()) groups.push_back({&r});
    else g->push_back(&r);
  }
  std::sort(groups.begin(), groups.end(), [](const auto& a, const auto& b) {
    return a.front()->ced_j_m3 != b.front()->ced_j_m3 ? a.front()->ced_j_m3 < b.front()->ced_j_m3
                                                      : a.front()->aed_j_m3 < b.front()->aed_j_m3;
  });
  for (const auto& g : groups) res.ceds.push_back(analyse_one(g, m, res.field, o));
  return res;
}

}  // namespace dd::calib
