#pragma once
/// The report of a calibration folder: report.md for people, report.json for scripts, and the figures (PNG + SVG,
/// off-screen with cairo as dem-iso's): NROY projections per wave, emulator diagnostics, and the paper-style
/// overlap of the +-band regions at CED slices drawn from the emulators.
#include <string>
#include <vector>

namespace dd::calib {

struct CalibrationState;

/// Writes DIR/report.md, DIR/report.json and (with `plots`) the figures; every file by temp + rename.
void write_calibration_report(const CalibrationState& s, const std::string& dir, bool plots);

/// Figures (calib_plots.cpp); each returns the file stems written (without extension, relative to `dir`).
std::vector<std::string> plot_nroy_projections(const CalibrationState& s, const std::string& dir);
std::vector<std::string> plot_emulator_diagnostics(const CalibrationState& s, const std::string& dir);
/// Needs parameters named friction_pp and rolling_friction; empty (and a note in `why_not`) otherwise.
std::vector<std::string> plot_band_overlaps(const CalibrationState& s, const std::string& dir, std::string& why_not);
/// CED values of the overlap slices: report.ced_slices, else the posterior's quantiles and median.
std::vector<double> ced_slices(const CalibrationState& s);

}  // namespace dd::calib
