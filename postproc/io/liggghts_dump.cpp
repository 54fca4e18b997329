#include "postproc/io/liggghts_dump.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "postproc/errors.hpp"
#include "postproc/io/atomic_write.hpp"
#include "solver/core/errors.hpp"
#include "solver/io/safe_file.hpp"

namespace dd::postproc {

namespace {

struct LineReader {
  std::ifstream in;
  std::string path;
  long line_no = 0;
  std::string line;
  std::uintmax_t size = 0;  ///< of the file, bytes (0: unknown)
  bool next() {
    if (!std::getline(in, line)) return false;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  }
  [[noreturn]] void fail(const std::string& what) const { throw InputError(path, what, line_no); }
  void expect_item(const std::string& prefix) {
    if (!next()) fail("truncated: expected 'ITEM: " + prefix + "'");
    if (line.rfind("ITEM: " + prefix, 0) != 0) fail("expected 'ITEM: " + prefix + "', found '" + line + "'");
  }
};

double to_double(const std::string& tok, LineReader& r) {
  char* end = nullptr;
  const double v = std::strtod(tok.c_str(), &end);
  if (end == tok.c_str() || *end != '\0') r.fail("not a number: '" + tok + "'");
  return v;
}

struct Columns {
  int id = -1, x = -1, y = -1, z = -1, radius = -1;
  bool scaled = false, diameter = false;
  std::size_t count = 0;
};

Columns parse_columns(const std::string& header, LineReader& r) {
  std::istringstream ss(header.substr(std::string("ITEM: ATOMS").size()));
  std::vector<std::string> names;
  for (std::string n; ss >> n;) names.push_back(n);
  Columns c;
  c.count = names.size();
  int type = -1;
  for (int i = 0; i < static_cast<int>(names.size()); ++i) {
    const std::string& n = names[static_cast<std::size_t>(i)];
    if (n == "id") c.id = i;
    else if (n == "type") type = i;
    else if (n == "x" || n == "xu") c.x = i;
    else if (n == "y" || n == "yu") c.y = i;
    else if (n == "z" || n == "zu") c.z = i;
    else if (n == "radius") c.radius = i;
    else if (n == "diameter" && c.radius < 0) { c.radius = i; c.diameter = true; }
  }
  if (c.x < 0 && c.y < 0 && c.z < 0) {
    for (int i = 0; i < static_cast<int>(names.size()); ++i) {
      const std::string& n = names[static_cast<std::size_t>(i)];
      if (n == "xs") c.x = i;
      if (n == "ys") c.y = i;
      if (n == "zs") c.z = i;
    }
    c.scaled = true;
  }
  std::string missing;
  if (c.id < 0) missing += " id";
  if (type < 0) missing += " type";
  if (c.x < 0) missing += " x";
  if (c.y < 0) missing += " y";
  if (c.z < 0) missing += " z";
  if (c.radius < 0) missing += " radius";
  if (!missing.empty())
    r.fail("ITEM: ATOMS lacks needed column(s):" + missing +
           " (has: " + header.substr(std::min<std::size_t>(header.size(), 12)) + ")");
  return c;
}

/// Reads the frame whose "ITEM: TIMESTEP" line was just consumed.
DumpFrame read_frame(LineReader& r) {
  DumpFrame f;
  if (!r.next()) r.fail("truncated: missing timestep value");
  const double ts = to_double(r.line, r);
  if (!(std::abs(ts) < 9e18)) r.fail("bad timestep '" + r.line + "'");
  f.timestep = static_cast<long>(ts);
  r.expect_item("NUMBER OF ATOMS");
  if (!r.next()) r.fail("truncated: missing atom count");
  const double nd = to_double(r.line, r);
  if (nd < 0) r.fail("negative atom count");
  if (!(nd < 9e18)) r.fail("bad atom count '" + r.line + "'");
  const std::size_t n = static_cast<std::size_t>(nd);
  r.expect_item("BOX BOUNDS");
  std::array<std::array<double, 2>, 3> box{};
  for (int d = 0; d < 3; ++d) {
    if (!r.next()) r.fail("truncated in BOX BOUNDS");
    std::istringstream ss(r.line);
    std::string lo, hi;
    if (!(ss >> lo >> hi)) r.fail("BOX BOUNDS line needs two numbers");
    box[static_cast<std::size_t>(d)] = {to_double(lo, r), to_double(hi, r)};
  }
  r.expect_item("ATOMS");
  const Columns c = parse_columns(r.line, r);
  // The count the header declares against the bytes left: an atom line holds at least a character and its
  // newline. A header claiming 1e18 atoms is refused here instead of exhausting memory.
  const auto here = r.in.tellg();
  if (here >= 0 && r.size > 0) {
    const auto pos = static_cast<std::uintmax_t>(here);
    const std::uintmax_t left = r.size > pos ? r.size - pos : 0;
    if (n > left / 2)
      r.fail("truncated: timestep " + std::to_string(f.timestep) + " promises " + std::to_string(n) +
             " atoms, more than the " + std::to_string(left) + " bytes left in the file can hold");
  }
  f.particles.position_m.reserve(n);
  f.particles.radius_m.reserve(n);
  std::vector<std::string> tok(c.count);
  for (std::size_t i = 0; i < n; ++i) {
    if (!r.next())
      r.fail("truncated: timestep " + std::to_string(f.timestep) + " promises " + std::to_string(n) +
             " atoms, file ends after " + std::to_string(i));
    std::istringstream ss(r.line);
    std::size_t k = 0;
    for (; k < c.count && ss >> tok[k]; ++k) {
    }
    if (k < c.count)
      r.fail("atom line has " + std::to_string(k) + " values, header names " + std::to_string(c.count) +
             (r.line.rfind("ITEM:", 0) == 0 ? " (fewer atoms than NUMBER OF ATOMS)" : ""));
    Eigen::Vector3d p(to_double(tok[static_cast<std::size_t>(c.x)], r), to_double(tok[static_cast<std::size_t>(c.y)], r),
                      to_double(tok[static_cast<std::size_t>(c.z)], r));
    if (!p.allFinite()) r.fail("position is not a finite number");
    if (c.scaled) {
      for (int d = 0; d < 3; ++d) p[d] = box[static_cast<std::size_t>(d)][0] + p[d] * (box[static_cast<std::size_t>(d)][1] - box[static_cast<std::size_t>(d)][0]);
    }
    double rad = to_double(tok[static_cast<std::size_t>(c.radius)], r);
    if (c.diameter) rad *= 0.5;
    if (!(rad > 0.0) || !std::isfinite(rad)) r.fail("radius must be a finite number > 0");
    f.particles.position_m.push_back(p);
    f.particles.radius_m.push_back(rad);
  }
  f.particles.source = r.path + ":timestep " + std::to_string(f.timestep);
  return f;
}

LineReader open_dump(const std::string& path) {
  if (std::filesystem::is_directory(path)) throw IoError(path, "cannot open dump file (a folder)");
  if (std::filesystem::exists(path) && !std::filesystem::is_regular_file(path))
    throw InputError(path, "not a regular file (a device or pipe cannot be a dump)");
  LineReader r{std::ifstream(path), path, 0, {}, 0};
  if (!r.in) throw IoError(path, "cannot open dump file");
  std::error_code ec;
  if (std::filesystem::is_regular_file(path, ec)) r.size = std::filesystem::file_size(path, ec);
  if (ec) r.size = 0;
  return r;
}

/// Calls `on_frame` for each frame; returns the number of frames.
template <class F>
std::size_t scan(const std::string& path, F on_frame) {
  LineReader r = open_dump(path);
  std::size_t frames = 0;
  while (r.next()) {
    if (r.line.find_first_not_of(" \t") == std::string::npos) continue;
    if (r.line.rfind("ITEM: TIMESTEP", 0) != 0) r.fail("expected 'ITEM: TIMESTEP', found '" + r.line + "'");
    on_frame(read_frame(r));
    ++frames;
  }
  if (frames == 0) throw InputError(path, "empty dump file: no 'ITEM: TIMESTEP' frame");
  return frames;
}

}  // namespace

DumpFrame read_liggghts_dump(const std::string& path, long timestep) {
  DumpFrame chosen;
  bool found = false;
  scan(path, [&](DumpFrame&& f) {
    if (timestep < 0 || f.timestep == timestep) {
      chosen = std::move(f);
      found = true;
    }
  });
  if (!found) throw InputError(path, "no frame with timestep " + std::to_string(timestep));
  return chosen;
}

std::vector<long> list_dump_timesteps(const std::string& path) {
  std::vector<long> out;
  scan(path, [&](DumpFrame&& f) { out.push_back(f.timestep); });
  return out;
}

bool looks_like_liggghts_dump(const std::string& path) {
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    return line.rfind("ITEM: TIMESTEP", 0) == 0;
  }
  return false;
}

std::string liggghts_dump_text(const Particles& p, long timestep) {
  std::ostringstream out;
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (const auto& x : p.position_m)
    for (int d = 0; d < 3; ++d) {
      lo[d] = std::min(lo[d], x[d]);
      hi[d] = std::max(hi[d], x[d]);
    }
  out.precision(9);
  out << "ITEM: TIMESTEP\n" << timestep << "\nITEM: NUMBER OF ATOMS\n" << p.size() << "\nITEM: BOX BOUNDS ff ff ff\n";
  for (int d = 0; d < 3; ++d) out << (p.size() ? lo[d] : 0.0) << " " << (p.size() ? hi[d] : 0.0) << "\n";
  out << "ITEM: ATOMS id type x y z radius\n";
  for (std::size_t i = 0; i < p.size(); ++i)
    out << i + 1 << " 1 " << p.position_m[i].x() << " " << p.position_m[i].y() << " " << p.position_m[i].z() << " "
        << p.radius_m[i] << "\n";
  return out.str();
}

void write_liggghts_dump(const std::string& path, const Particles& p, long timestep) {
  try {
    dd::io::write_file_atomic(path, liggghts_dump_text(p, timestep));
  } catch (const dd::IoError& e) {
    throw as_postproc_io_error(path, e);
  }
}

}  // namespace dd::postproc
