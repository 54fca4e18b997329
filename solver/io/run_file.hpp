#pragma once
/// The run file (HDF5; layout in docs/coordinates-and-run-file.md) and the settled-packing file.
#include <string>

#include "solver/case/case_config.hpp"
#include "solver/run/drawdown_run.hpp"
#include "solver/sim/particles.hpp"

namespace dd::io {

/// Writes the complete run file to `path` via `path.part` and a rename, so a crash never leaves a file that
/// looks complete.
void write_run_file(const std::string& path, const CaseConfig& c, const RunResult& r);
/// The bytes of that run file (for commands that publish it together with other outputs, io::OutputSet).
std::string run_file_image(const CaseConfig& c, const RunResult& r);

struct Packing {
  Particles particles;
  double fill_top_z_m = 0.0;
};

/// A settled packing: ids, positions and radii plus the fill top, for reuse by `fill.packing_file`.
void write_packing(const std::string& path, const CaseConfig& c, const Particles& p, double fill_top_z_m);
std::string packing_image(const CaseConfig& c, const Particles& p, double fill_top_z_m);
/// Reads a packing and checks it against the case (finite, radii within the distribution, inside the upper box);
/// a file that crashes libhdf5 (damaged) is an IoError, not a crash.
Packing read_packing(const std::string& path, const CaseConfig& c);

/// ParaView PolyData (.vtp, ASCII) of one snapshot: points with radius, velocity, angular velocity, id.
void write_vtp(const std::string& path, const Snapshot& s);
/// A .pvd collection that lists the .vtp files with their times.
void write_pvd(const std::string& path, const std::vector<std::string>& files, const std::vector<double>& times);

}  // namespace dd::io
