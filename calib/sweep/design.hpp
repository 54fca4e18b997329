#pragma once
/// Sweep design (TOML, docs/calibration.md "Design file") and its expansion into runs with stable ids.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace dd::calib {

struct Axis {
  std::string key;              ///< dotted case key, e.g. "contact.friction_pp"
  std::vector<double> values;   ///< grid axis (tensor product with the other grid axes)
  double lo = 0, hi = 0;        ///< range axis, sampled jointly by [sampling]
  bool is_range = false;
  bool log = false;             ///< sample a range axis uniformly in log
  std::string same_as;          ///< tied axis: takes the value of another key (e.g. AED = CED)
};

struct Design {
  std::string source;     ///< the design file
  std::string base_case;  ///< absolute path of the base case file
  std::vector<Axis> axes;
  std::string sampling = "lhs";  ///< "lhs" | "sobol", for the range axes
  int count = 0;                 ///< sampled points of the range axes
  std::uint64_t seed = 1;
};

/// One run: sorted key -> value text (the exact text passed to --set and hashed).
using Assignment = std::map<std::string, std::string>;

struct PlannedRun {
  std::string run_id;
  Assignment set;
};

/// Parses a design file; relative base_case paths are relative to the design file. Throws InputError.
Design read_design(const std::string& path);
/// Grid product x sampled points; tied axes filled in. Order: grid axes vary slowest in file order, then samples.
std::vector<PlannedRun> expand(const Design& d);

/// FNV-1a 64-bit hash.
std::uint64_t fnv1a64(const std::string& s);
/// 16 hex digits of fnv1a64 over "key=value\n" lines in key order.
std::string run_id_of(const Assignment& a);
/// Shortest round-tripping decimal text of a value ("0.7", "700000").
std::string value_text(double v);

}  // namespace dd::calib
