#include "postproc/batch/table.hpp"

#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

namespace dd::postproc {

namespace {

Stat stat_of(const std::vector<double>& v) {
  Stat s;
  s.n = v.size();
  if (v.empty()) return s;
  for (double x : v) s.mean += x;
  s.mean /= static_cast<double>(v.size());
  if (v.size() > 1) {
    double ss = 0;
    for (double x : v) ss += (x - s.mean) * (x - s.mean);
    s.std = std::sqrt(ss / static_cast<double>(v.size() - 1));
  }
  return s;
}

std::string num(double v, int prec = 3) {
  if (!std::isfinite(v)) return "";
  char b[48];
  std::snprintf(b, sizeof b, "%.*f", prec, v);
  return b;
}

std::string json_num(double v, int prec = 4) { return std::isfinite(v) ? num(v, prec) : "null"; }

std::string json_str(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      o += ' ';
      continue;
    }
    o += c;
  }
  return o + "\"";
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string o = "\"";
  for (char c : s) o += c == '"' ? std::string("\"\"") : std::string(1, c);
  return o + "\"";
}

std::string stat_json(const Stat& s) {
  return "{\"mean\": " + json_num(s.n ? s.mean : NAN) + ", \"std\": " + json_num(s.n ? s.std : NAN) +
         ", \"n\": " + std::to_string(s.n) + "}";
}

}  // namespace

std::vector<OpeningAggregate> aggregate_by_opening(const std::vector<ResultRow>& rows) {
  struct Acc {
    std::vector<double> mass, shear, aor, surface;
    std::map<std::string, double> mass_by_file;
  };
  std::map<long, Acc> groups;  // key: opening in 0.1 mm, LONG_MIN = unknown
  for (const auto& r : rows) {
    const long key = std::isfinite(r.opening_mm) ? std::lround(10.0 * r.opening_mm) : -1;
    Acc& a = groups[key];
    if (r.mass_loss_kg) a.mass_by_file[r.file] = *r.mass_loss_kg;
    if (!std::isfinite(r.angle_deg)) continue;
    if (r.quantity == "shear") a.shear.push_back(r.angle_deg);
    else if (r.quantity == "aor") a.aor.push_back(r.angle_deg);
    else a.surface.push_back(r.angle_deg);
  }
  std::vector<OpeningAggregate> out;
  for (auto& [key, a] : groups) {
    OpeningAggregate g;
    g.opening_mm = key < 0 ? NAN : key / 10.0;
    for (const auto& [f, m] : a.mass_by_file) a.mass.push_back(m);
    g.mass_loss_kg = stat_of(a.mass);
    g.shear_deg = stat_of(a.shear);
    g.aor_deg = stat_of(a.aor);
    g.surface_deg = stat_of(a.surface);
    out.push_back(g);
  }
  return out;
}

std::string rows_to_csv(const std::vector<ResultRow>& rows) {
  std::ostringstream s;
  s << "file,kind,opening_mm,quantity,side,angle_deg,uncertainty_deg,r2,n_points,flag,mass_loss_kg,particles,"
       "particles_outside\n";
  auto count = [](const std::optional<std::size_t>& n) { return n ? std::to_string(*n) : std::string(); };
  for (const auto& r : rows)
    s << csv_field(r.file) << ',' << r.kind << ',' << num(r.opening_mm, 1) << ',' << r.quantity << ',' << r.side
      << ',' << num(r.angle_deg) << ',' << num(r.uncertainty_deg) << ',' << num(r.r2, 4) << ',' << r.n_points << ','
      << r.flag << ',' << (r.mass_loss_kg ? num(*r.mass_loss_kg) : "") << ',' << count(r.particles) << ','
      << count(r.particles_outside) << '\n';
  return s.str();
}

std::string aggregate_to_csv(const std::vector<OpeningAggregate>& agg) {
  std::ostringstream s;
  s << "opening_mm,mass_loss_kg_mean,mass_loss_kg_std,mass_loss_n,shear_deg_mean,shear_deg_std,shear_n,"
       "aor_deg_mean,aor_deg_std,aor_n,surface_deg_mean,surface_deg_std,surface_n\n";
  auto st = [](const Stat& x) {
    return (x.n ? num(x.mean) : "") + "," + (x.n ? num(x.std) : "") + "," + std::to_string(x.n);
  };
  for (const auto& g : agg)
    s << num(g.opening_mm, 1) << ',' << st(g.mass_loss_kg) << ',' << st(g.shear_deg) << ',' << st(g.aor_deg) << ','
      << st(g.surface_deg) << '\n';
  return s.str();
}

std::string to_json(const std::vector<ResultRow>& rows, const std::vector<OpeningAggregate>& agg) {
  std::ostringstream s;
  s << "{\n  \"rows\": [";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    s << (i ? "," : "") << "\n    {\"file\": " << json_str(r.file) << ", \"kind\": " << json_str(r.kind)
      << ", \"opening_mm\": " << json_num(r.opening_mm, 1) << ", \"quantity\": " << json_str(r.quantity)
      << ", \"side\": " << json_str(r.side) << ", \"angle_deg\": " << json_num(r.angle_deg)
      << ", \"uncertainty_deg\": " << json_num(r.uncertainty_deg) << ", \"r2\": " << json_num(r.r2)
      << ", \"n_points\": " << r.n_points << ", \"flag\": " << json_str(r.flag)
      << ", \"mass_loss_kg\": " << (r.mass_loss_kg ? json_num(*r.mass_loss_kg) : "null")
      << ", \"particles\": " << (r.particles ? std::to_string(*r.particles) : "null")
      << ", \"particles_outside\": " << (r.particles_outside ? std::to_string(*r.particles_outside) : "null") << "}";
  }
  s << "\n  ],\n  \"by_opening\": [";
  for (std::size_t i = 0; i < agg.size(); ++i) {
    const auto& g = agg[i];
    s << (i ? "," : "") << "\n    {\"opening_mm\": " << json_num(g.opening_mm, 1)
      << ", \"mass_loss_kg\": " << stat_json(g.mass_loss_kg) << ", \"shear_angle_deg\": " << stat_json(g.shear_deg)
      << ", \"angle_of_repose_deg\": " << stat_json(g.aor_deg) << ", \"surface_angle_deg\": " << stat_json(g.surface_deg)
      << "}";
  }
  s << "\n  ]\n}\n";
  return s.str();
}

std::string to_console(const std::vector<ResultRow>& rows, const std::vector<OpeningAggregate>& agg) {
  std::ostringstream s;
  char b[256];
  std::snprintf(b, sizeof b, "%-40s %-8s %-6s %9s %7s %7s %5s  %s\n", "file", "quantity", "side", "angle_deg", "+-",
                "R2", "n", "flag");
  s << b;
  for (const auto& r : rows) {
    std::string f = r.file.size() > 40 ? "..." + r.file.substr(r.file.size() - 37) : r.file;
    const std::string ang = std::isfinite(r.angle_deg) ? num(r.angle_deg, 2) : "n/a";
    std::snprintf(b, sizeof b, "%-40s %-8s %-6s %9s %7s %7s %5zu  %s\n", f.c_str(), r.quantity.c_str(),
                  r.side.c_str(), ang.c_str(), num(r.uncertainty_deg, 2).c_str(), num(r.r2, 3).c_str(), r.n_points,
                  r.flag.c_str());
    s << b;
  }
  s << "\nper opening (mean +- std, n):\n";
  auto st = [](const Stat& x) {
    return x.n ? num(x.mean, 2) + " +- " + num(x.std, 2) + " (" + std::to_string(x.n) + ")" : std::string("n/a");
  };
  for (const auto& g : agg) {
    const std::string op = std::isfinite(g.opening_mm) ? num(g.opening_mm, 1) + " mm" : "unknown";
    s << "  " << op << ": mass loss " << st(g.mass_loss_kg) << " kg; shear " << st(g.shear_deg) << " deg; AOR "
      << st(g.aor_deg) << " deg";
    if (g.surface_deg.n) s << "; surface " << st(g.surface_deg) << " deg";
    s << "\n";
  }
  return s.str();
}

}  // namespace dd::postproc
