#pragma once
/// Text output shared by the reports of dem-iso and dem-diagnose: JSON numbers and strings, and files written
/// whole or not at all (a .part file renamed into place), so a stopped run leaves no half report.
#include <cmath>
#include <sstream>
#include <string>

#include "calib/errors.hpp"
#include "solver/core/errors.hpp"
#include "solver/io/safe_file.hpp"

namespace dd::calib {

/// A JSON number with `prec` significant digits; NaN and infinities as null.
inline std::string json_num(double v, int prec = 6) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream os;
  os.precision(prec);
  os << v;
  return os.str();
}

/// A JSON string literal (quotes, backslashes and newlines escaped).
inline std::string json_quote(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (c == '\n') {
      o += "\\n";
      continue;
    }
    o += c;
  }
  return o + "\"";
}

/// Writes `text` to path.part (every write, the fsync and the close checked) and renames it to `path`; with
/// `outputs`, only stages it there (published when the caller commits the set). Throws dd::IoError naming the
/// file; a failed write leaves neither `path` nor the .part file.
inline void write_text_atomic(const std::string& path, const std::string& text, dd::io::OutputSet* outputs = nullptr) {
  if (outputs) outputs->add(path, text);
  else dd::io::write_file_atomic(path, text);
}

/// Publishes a command's staged outputs together (dd::io::OutputSet::commit); dd::IoError on failure.
inline void commit_outputs(dd::io::OutputSet& outputs) { outputs.commit(); }

}  // namespace dd::calib
