#pragma once
/// Minimal RFC-4180 CSV: a header row, then rows of fields; fields containing a comma, quote or newline are
/// quoted with doubled quotes inside.
#include <string>
#include <vector>

namespace dd::io {
class OutputSet;
}

namespace dd::calib {

struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;

  /// Column index of `name`, or -1.
  int column(const std::string& name) const;
};

/// Reads a CSV file; throws InputError (with the line number) on a ragged row or an unreadable file.
CsvTable read_csv(const std::string& path);
/// Writes `table` to `path` atomically (path.tmp, every write checked, then rename); with `outputs`, only stages
/// it there. Throws dd::IoError naming the file (and leaves neither file) on failure.
void write_csv(const std::string& path, const CsvTable& table, dd::io::OutputSet* outputs = nullptr);
/// The CSV text of `table`.
std::string csv_text(const CsvTable& table);
/// Quotes one field if needed.
std::string csv_field(const std::string& value);

}  // namespace dd::calib
