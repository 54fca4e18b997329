// A stand-in for the solver CLI in the dem-sweep tests: takes dem-run's arguments, appends the run's file name
// to $FAKE_DEM_LOG, and writes a minimal run file whose /summary attrs come from an analytic function:
//   mass_loss_kg = 10 * slot_width_m / 0.15 * (1.5 - mu_pp - 0.5 mu_r); flow_state = arching if < 1.
// $FAKE_DEM_ABORT_ON_CALL=k: abort() on the k-th call (counted in the log) without writing a file.
// $FAKE_DEM_UNSTABLE_MU_PP=x: exit 3 with status "unstable" when mu_pp >= x.
// $FAKE_DEM_FAIL_MU_R=x: exit 1 without a file when mu_r >= x.
// $FAKE_DEM_CED_SCALE=S (J/m^3): mass_loss_kg is multiplied by max(0, 1 - CED / S), CED from the key ending in
//   ced_j_m3 (for dem-sweep bounds); unset: no CED dependence.
// $FAKE_DEM_PIDFILE=F: append this process's pid to F first. $FAKE_DEM_SLEEP_S=s: sleep s seconds before writing
//   (the dem-sweep stop and lock tests); a SIGTERM meanwhile ends it with exit 5, as dem-run's checkpoint-and-stop.
#include <hdf5.h>
#include <unistd.h>

#include <csignal>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <string>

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
  double mass = 10 * slot / 0.15 * (1.5 - mu_pp - 0.5 * mu_r);
  if (const double scale = env_or("FAKE_DEM_CED_SCALE", 0); scale > 0) {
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
  H5Fclose(f);
  std::rename(part.c_str(), out.c_str());
  return unstable ? 3 : 0;
}
