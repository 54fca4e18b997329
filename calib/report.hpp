#pragma once
/// The dem-iso report: Markdown for people, JSON for scripts (schema in docs/calibration.md "Report").
#include <string>

#include "iso.hpp"

namespace dd::calib {

std::string report_markdown(const IsoResult& r);
std::string report_json(const IsoResult& r);
/// Writes report.md and report.json into `dir` (created if missing).
void write_report(const IsoResult& r, const std::string& dir);

}  // namespace dd::calib
