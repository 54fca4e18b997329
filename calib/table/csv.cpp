#include "calib/table/csv.hpp"

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "calib/errors.hpp"
#include "solver/core/errors.hpp"
#include "solver/io/safe_file.hpp"

namespace dd::calib {

int CsvTable::column(const std::string& name) const {
  for (size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return static_cast<int>(i);
  return -1;
}

namespace {

/// Splits the whole text into records, honouring quotes (a quoted field may hold newlines).
std::vector<std::vector<std::string>> parse(const std::string& text) {
  std::vector<std::vector<std::string>> records;
  std::vector<std::string> record;
  std::string field;
  bool quoted = false, any = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
      continue;
    }
    if (c == '"') {
      quoted = true;
      any = true;
    } else if (c == ',') {
      record.push_back(field);
      field.clear();
      any = true;
    } else if (c == '\n' || c == '\r') {
      if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
      if (any || !field.empty()) {
        record.push_back(field);
        records.push_back(record);
      }
      record.clear();
      field.clear();
      any = false;
    } else {
      field += c;
      any = true;
    }
  }
  if (any || !field.empty()) {
    record.push_back(field);
    records.push_back(record);
  }
  return records;
}

}  // namespace

CsvTable read_csv(const std::string& path) {
  // Not /dev/zero, not a folder: dd::ConfigError; missing or unreadable: dd::IoError, each naming the file.
  const std::string text = dd::io::read_input_file(path, std::uint64_t{1} << 28, "CSV file");
  auto records = parse(text);
  if (records.empty()) throw InputError(path, "empty CSV file (no header)");
  CsvTable t;
  t.header = records.front();
  for (size_t i = 1; i < records.size(); ++i) {
    if (records[i].size() != t.header.size())
      throw InputError(path, "line " + std::to_string(i + 1) + ": " + std::to_string(records[i].size()) +
                                 " fields, header has " + std::to_string(t.header.size()));
    t.rows.push_back(std::move(records[i]));
  }
  return t;
}

std::string csv_field(const std::string& value) {
  if (value.find_first_of(",\"\n\r") == std::string::npos) return value;
  std::string out = "\"";
  for (char c : value) out += (c == '"') ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string csv_text(const CsvTable& table) {
  std::ostringstream out;
  auto line = [&](const std::vector<std::string>& r) {
    for (size_t i = 0; i < r.size(); ++i) out << (i ? "," : "") << csv_field(r[i]);
    out << '\n';
  };
  line(table.header);
  for (const auto& r : table.rows) line(r);
  return out.str();
}

void write_csv(const std::string& path, const CsvTable& table, dd::io::OutputSet* outputs) {
  if (outputs) outputs->add(path, csv_text(table), path + ".tmp");
  else dd::io::write_file_atomic(path, csv_text(table), ".tmp");
}

}  // namespace dd::calib
