#pragma once
/// The dem-iso report: Markdown for people, JSON for scripts (schema in docs/calibration.md "Report").
#include <string>

#include "calib/surface/iso.hpp"

namespace dd::io {
class OutputSet;
}

namespace dd::calib {

std::string report_markdown(const IsoResult& r);
std::string report_json(const IsoResult& r);
/// Writes report.md and report.json into `dir` (created if missing); with `outputs`, only stages them there.
void write_report(const IsoResult& r, const std::string& dir, dd::io::OutputSet* outputs = nullptr);
/// dem-iso's outputs: the report and (with `plots`) every figure (plot_all), published together or not at all.
void write_report_and_plots(const IsoResult& r, const std::string& dir, bool plots);

}  // namespace dd::calib
