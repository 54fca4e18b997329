// A stand-in for the solver CLI in the dem-sweep tests: takes dem-run's arguments, appends the run's file name
// to $FAKE_DEM_LOG, and writes a minimal run file whose /summary attrs come from an analytic function:
//   mass_loss_kg = 10 * slot_width_m / 0.15 * (1.5 - mu_pp - 0.5 mu_r); flow_state = arching if < 1.
// $FAKE_DEM_ABORT_ON_CALL=k: abort() on the k-th call (counted in the log) without writing a file.
// $FAKE_DEM_UNSTABLE_MU_PP=x: exit 3 with status "unstable" when mu_pp >= x.
// $FAKE_DEM_FAIL_MU_R=x: exit 1 without a file when mu_r >= x.
// $FAKE_DEM_CED_SCALE=S (J/m^3): mass_loss_kg is multiplied by max(0, 1 - CED / S), CED from the key ending in
//   ced_j_m3 (for dem-sweep bounds); unset: no CED dependence.
// $FAKE_DEM_MODEL=calib: the dem-calibrate tests' model instead (mu_pp, mu_r, CED and AED, keys ending in
//   friction_pp, rolling_friction, ced_j_m3, aed_j_m3; AED absent or -1: = CED), with a load-cell series:
//   s = slot / 0.15, g = 1.5 - mu_pp - 0.5 mu_r, h = 1.2 - 0.2 mu_pp - 0.6 mu_r, c = CED / 1e6, a = AED / 1e6,
//   mass_loss_kg = max(0.02, 10 s (g - 0.8 c / s) (1 + n)), flow_rate_kg_s = max(0.01, 20 s^1.5 (h - 0.8 a / s) (1 + n'))
//   (arching below 1 kg), where n, n' are $FAKE_DEM_NOISE (relative sd, default 0) times standard normals drawn
//   from a hash of every --set value: a replicate with another run.seed scatters, the same run repeats exactly.
//   An absent contact.friction_pp or contact.rolling_friction is 0 (main() reads both first).
//   Two further terms for the dem-diagnose tests (diagnose_fake_test.cpp), each 0 when its key is absent, so the
//   model above is unchanged without them; with them the sums inside the max() become
//     mass_loss_kg:   10 s (g - 0.8 c / s) - 6 k (0.6 / s)^2 - 3 f b
//     flow_rate_kg_s: 20 s^1.5 (h - 0.8 a / s) + 6 f b
//   - capillary-bridge candidate, k = the key ending capillary_surface_tension_n_m (N/m; absent: 0): bridges hold
//     back the narrow openings most, and leave the flow rate alone. CED's mass term is the same at every opening
//     and AED's acts on the flow rate only, so no candidate or base parameter has this shape over the slot width.
//   - out-of-family term, f = walls.friction - 0.41 (absent: 0; 0.41 is data/cases/diagnose.toml's value) and
//     b = exp(-((s - 0.8) / 0.08)^2): a bump at one slot width (0.12 m) that lowers the mass loss and raises the
//     flow rate. Every other term is smooth and monotone in s, and lowers (or raises) both responses together, so
//     no combination of base parameters, AED and capillary strength follows it.
// $FAKE_DEM_PIDFILE=F: append this process's pid to F first. $FAKE_DEM_SLEEP_S=s: sleep s seconds before writing
//   (the dem-sweep stop and lock tests); a SIGTERM meanwhile ends it with exit 5, as dem-run's checkpoint-and-stop.
#include <hdf5.h>
#include <unistd.h>

#include <csignal>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <string>
#include <vector>

namespace {

void attr_double(hid_t g, const char* name, double v) {
  const hid_t sp = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(g, name, H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_DOUBLE, &v);
  H5Aclose(a);
  H5Sclose(sp);
}

/// Variable-length UTF-8, as dem-run writes its string attributes (solver/io/h5.cpp).
void attr_string(hid_t g, const char* name, const std::string& v) {
  const hid_t sp = H5Screate(H5S_SCALAR);
  const hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, H5T_VARIABLE);
  H5Tset_cset(t, H5T_CSET_UTF8);
  const hid_t a = H5Acreate2(g, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
  const char* p = v.c_str();
  H5Awrite(a, t, &p);
  H5Aclose(a);
  H5Tclose(t);
  H5Sclose(sp);
}

double env_or(const char* name, double fallback) {
  const char* v = std::getenv(name);
  return v ? std::atof(v) : fallback;
}

double leaf(const std::map<std::string, double>& set, const std::string& name, double fallback) {
  for (const auto& [k, v] : set)
    if (k.size() >= name.size() && k.compare(k.size() - name.size(), name.size(), name) == 0) return v;
  return fallback;
}

/// Standard normal from a 64-bit hash (FNV-1a of the --set text, salted), by Box-Muller.
double normal_of(const std::string& text, unsigned salt) {
  std::uint64_t h = 14695981039346656037ull ^ salt;
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ull;
  const double u1 = (double(h >> 11) + 0.5) / 9007199254740992.0;
  h = (h ^ 0x9e3779b97f4a7c15ull) * 1099511628211ull;
  const double u2 = double(h >> 11) / 9007199254740992.0;
  return std::sqrt(-2 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

struct CalibModel {
  double mass_kg, rate_kg_s;
};

CalibModel calib_model(const std::map<std::string, double>& set, double slot) {
  std::string text;
  for (const auto& [k, v] : set) text += k + "=" + std::to_string(v) + "\n";
  const double s = slot / 0.15, noise = env_or("FAKE_DEM_NOISE", 0);
  const double mu_pp = leaf(set, "friction_pp", 0.5), mu_r = leaf(set, "rolling_friction", 0.3);
  const double c = leaf(set, "ced_j_m3", 0) / 1e6, aed = leaf(set, "aed_j_m3", -1), a = aed < 0 ? c : aed / 1e6;
  const double g = 1.5 - mu_pp - 0.5 * mu_r, h = 1.2 - 0.2 * mu_pp - 0.6 * mu_r;
  const double k = leaf(set, "capillary_surface_tension_n_m", 0);
  const auto wf = set.find("walls.friction");
  const double f = wf == set.end() ? 0 : wf->second - 0.41, b = std::exp(-std::pow((s - 0.8) / 0.08, 2));
  const double mass = 10 * s * (g - 0.8 * c / s) - 6 * k * std::pow(0.6 / s, 2) - 3 * f * b;
  const double rate = 20 * std::pow(s, 1.5) * (h - 0.8 * a / s) + 6 * f * b;
  return {std::max(0.02, mass * (1 + noise * normal_of(text, 1))),
          std::max(0.01, rate * (1 + noise * normal_of(text, 2)))};
}

void dataset(hid_t g, const char* name, const std::vector<double>& v) {
  const hsize_t n = v.size();
  const hid_t sp = H5Screate_simple(1, &n, nullptr);
  const hid_t d = H5Dcreate2(g, name, H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(d);
  H5Sclose(sp);
}

/// /metadata flap_open_time_s and /loadcell: the upper box loses `mass` at a constant `rate` from t = 0.1 s.
void loadcell(hid_t f, double mass, double rate) {
  const double t_open = 0.1, m0 = 20.0;
  const hid_t md = H5Gcreate2(f, "metadata", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  attr_double(md, "flap_open_time_s", t_open);
  H5Gclose(md);
  std::vector<double> t, m;
  const double t_end = t_open + mass / rate + 0.2, dt = (t_end / 200);
  for (int i = 0; i <= 200; ++i) {
    t.push_back(i * dt);
    m.push_back(m0 - std::clamp(rate * (t.back() - t_open), 0.0, mass));
  }
  const hid_t lc = H5Gcreate2(f, "loadcell", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  dataset(lc, "time_s", t);
  dataset(lc, "mass_upper_kg", m);
  H5Gclose(lc);
}


}  // namespace

int main(int argc, char** argv) {
  std::map<std::string, double> set;
  std::string out;
  for (int i = 2; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--set") && i + 1 < argc) {
      const std::string kv = argv[++i];
      const size_t eq = kv.find('=');
      if (eq == std::string::npos) return 2;
      set[kv.substr(0, eq)] = std::atof(kv.c_str() + eq + 1);
    } else if (!std::strcmp(argv[i], "--out") && i + 1 < argc) {
      out = argv[++i];
    } else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) {
      ++i;
    }
  }
  if (argc < 2 || out.empty()) return 2;
  if (const char* al = std::getenv("FAKE_DEM_ARGV_LOG")) {  // the command line, one call per line
    std::ofstream log(al, std::ios::app);
    for (int i = 1; i < argc; ++i) log << argv[i] << (i + 1 < argc ? " " : "\n");
  }
  if (const char* pf = std::getenv("FAKE_DEM_PIDFILE")) std::ofstream(pf, std::ios::app) << getpid() << "\n";
  if (const double sleep_s = env_or("FAKE_DEM_SLEEP_S", 0); sleep_s > 0) {
    std::signal(SIGTERM, [](int) { _exit(5); });
    usleep(static_cast<useconds_t>(sleep_s * 1e6));
  }
  int calls = 1;
  if (const char* log = std::getenv("FAKE_DEM_LOG")) {
    {
      std::ifstream in(log);
      std::string line;
      while (std::getline(in, line)) ++calls;
    }
    std::ofstream(log, std::ios::app) << out.substr(out.find_last_of('/') + 1) << "\n";
  }
  if (calls == static_cast<int>(env_or("FAKE_DEM_ABORT_ON_CALL", -1))) std::abort();
  const double mu_pp = set["contact.friction_pp"], mu_r = set["contact.rolling_friction"];
  const double slot = set.count("apparatus.slot_width_m") ? set["apparatus.slot_width_m"] : 0.15;
  if (mu_r >= env_or("FAKE_DEM_FAIL_MU_R", 1e300)) return 1;
  const bool unstable = mu_pp >= env_or("FAKE_DEM_UNSTABLE_MU_PP", 1e300);
  const bool calib = std::getenv("FAKE_DEM_MODEL") && std::string(std::getenv("FAKE_DEM_MODEL")) == "calib";
  const CalibModel cm = calib ? calib_model(set, slot) : CalibModel{0, 0};
  double mass = calib ? cm.mass_kg : 10 * slot / 0.15 * (1.5 - mu_pp - 0.5 * mu_r);
  if (const double scale = env_or("FAKE_DEM_CED_SCALE", 0); scale > 0 && !calib) {
    double ced = 0;
    for (const auto& [k, v] : set)
      if (k.size() >= 8 && k.compare(k.size() - 8, 8, "ced_j_m3") == 0) ced = v;
    mass *= std::max(0.0, 1 - ced / scale);
  }
  const std::string part = out + ".part";
  const hid_t f = H5Fcreate(part.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) return 1;
  attr_string(f, "format", "drawdown-dem-run");
  const hid_t g = H5Gcreate2(f, "summary", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  attr_double(g, "mass_initial_kg", 20.0);
  attr_double(g, "mass_loss_kg", mass);
  attr_double(g, "mass_lower_kg", mass);
  attr_string(g, "flow_state", mass < 1 ? "arching" : "flow");
  attr_string(g, "status", unstable ? "unstable" : "ok");
  if (unstable) attr_string(g, "message", "overlap guard tripped");
  H5Gclose(g);
  if (calib) loadcell(f, mass, cm.rate_kg_s);
  H5Fclose(f);
  std::rename(part.c_str(), out.c_str());
  return unstable ? 3 : 0;
}
