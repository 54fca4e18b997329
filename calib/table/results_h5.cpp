#include "calib/table/results_h5.hpp"

#include <hdf5.h>

#include <cstdio>
#include <filesystem>
#include <functional>

#include "calib/errors.hpp"
#include "solver/core/errors.hpp"
#include "solver/io/h5.hpp"
#include "solver/io/safe_file.hpp"

namespace dd::calib {

namespace {

struct H5Closer {
  hid_t id;
  herr_t (*close)(hid_t);
  ~H5Closer() {
    if (id >= 0) close(id);
  }
};

void write_doubles(hid_t f, const std::string& name, const std::vector<double>& v, const std::string& path) {
  const hsize_t n = v.size();
  H5Closer sp{H5Screate_simple(1, &n, nullptr), H5Sclose};
  H5Closer ds{H5Dcreate2(f, name.c_str(), H5T_IEEE_F64LE, sp.id, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose};
  if (ds.id < 0 || (n && H5Dwrite(ds.id, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0))
    throw RunError(path + ": cannot write dataset " + name);
}

hid_t vlen_utf8() {
  const hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, H5T_VARIABLE);
  H5Tset_cset(t, H5T_CSET_UTF8);
  return t;
}

void write_strings(hid_t f, const std::string& name, const std::vector<std::string>& v, const std::string& path) {
  std::vector<const char*> p;
  for (const auto& s : v) p.push_back(s.c_str());
  const hsize_t n = v.size();
  H5Closer t{vlen_utf8(), H5Tclose};
  H5Closer sp{H5Screate_simple(1, &n, nullptr), H5Sclose};
  H5Closer ds{H5Dcreate2(f, name.c_str(), t.id, sp.id, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose};
  if (ds.id < 0 || (n && H5Dwrite(ds.id, t.id, H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data()) < 0))
    throw RunError(path + ": cannot write dataset " + name);
}

void write_attr(hid_t f, const char* name, const std::string& v) {
  H5Closer t{vlen_utf8(), H5Tclose};
  H5Closer sp{H5Screate(H5S_SCALAR), H5Sclose};
  H5Closer a{H5Acreate2(f, name, t.id, sp.id, H5P_DEFAULT, H5P_DEFAULT), H5Aclose};
  const char* p = v.c_str();
  H5Awrite(a.id, t.id, &p);
}

}  // namespace

void write_results_h5(const std::string& path, const std::vector<RunRecord>& rows, dd::io::OutputSet* outputs) {
  std::string image;
  try {
    dd::h5::Handle file = dd::h5::create_memory_file();
    H5Closer f{file.get(), [](hid_t) -> herr_t { return 0; }};  // closed by `file`
    {
      std::vector<std::string> cols = results_columns();
      cols.push_back("angle_flags");
      cols.push_back("flow_rate_kg_s");
      std::string joined;
      for (const auto& c : cols) joined += (joined.empty() ? "" : ",") + c;
      write_attr(f.id, "format", "drawdown-dem-results");
      const int version = 1;
      {
        H5Closer sp{H5Screate(H5S_SCALAR), H5Sclose};
        H5Closer a{H5Acreate2(f.id, "format_version", H5T_STD_I32LE, sp.id, H5P_DEFAULT, H5P_DEFAULT), H5Aclose};
        H5Awrite(a.id, H5T_NATIVE_INT, &version);
      }
      write_attr(f.id, "columns", joined);
      auto text = [&](const std::string& name, const std::function<std::string(const RunRecord&)>& get) {
        std::vector<std::string> v;
        for (const auto& r : rows) v.push_back(get(r));
        write_strings(f.id, name, v, path);
      };
      auto number = [&](const std::string& name, double RunRecord::*field) {
        std::vector<double> v;
        for (const auto& r : rows) v.push_back(r.*field);
        write_doubles(f.id, name, v, path);
      };
      text("run_id", [](const RunRecord& r) { return r.run_id; });
      text("status", [](const RunRecord& r) { return std::string(to_string(r.status)); });
      number("slot_width_m", &RunRecord::slot_width_m);
      number("friction_pp", &RunRecord::friction_pp);
      number("rolling_friction", &RunRecord::rolling_friction);
      number("ced_j_m3", &RunRecord::ced_j_m3);
      number("aed_j_m3", &RunRecord::aed_j_m3);
      number("mass_loss_kg", &RunRecord::mass_loss_kg);
      number("shear_angle_left_deg", &RunRecord::shear_angle_left_deg);
      number("shear_angle_right_deg", &RunRecord::shear_angle_right_deg);
      number("aor_left_deg", &RunRecord::aor_left_deg);
      number("aor_right_deg", &RunRecord::aor_right_deg);
      text("flow_state", [](const RunRecord& r) { return std::string(r.arching ? "arching" : "flow"); });
      text("message", [](const RunRecord& r) { return r.message; });
      text("angle_flags", [](const RunRecord& r) { return r.angle_flags; });
      number("flow_rate_kg_s", &RunRecord::flow_rate_kg_s);
    }
    image = dd::h5::file_image(file);
    file.close();
    if (outputs) outputs->add(path, image);
    else dd::io::write_file_atomic(path, image);
  } catch (const dd::IoError& e) {
    const std::string what = e.what();
    throw dd::IoError(what.rfind(path, 0) == 0 ? what : path + ": " + what);
  }
}

}  // namespace dd::calib
