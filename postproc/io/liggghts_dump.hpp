#pragma once
/// Reader of LIGGGHTS/LAMMPS `dump custom` text files ("ITEM: TIMESTEP / NUMBER OF ATOMS / BOX BOUNDS / ATOMS ...").
/// Needs columns id, type, x y z (or xu yu zu, or scaled xs ys zs) and radius (or diameter), any order.
/// Coordinates must be in the apparatus frame of docs/coordinates-and-run-file.md, metres.
#include <string>
#include <vector>

#include "postproc/particles/particles.hpp"

namespace dd::postproc {

struct DumpFrame {
  long timestep = 0;
  Particles particles;
};

/// Reads one frame: timestep < 0 = the last frame in the file, otherwise the frame with that timestep.
/// Throws IoError if the file cannot be opened, InputError (with line number) if it is truncated, malformed or
/// lacks a needed column.
DumpFrame read_liggghts_dump(const std::string& path, long timestep = -1);

/// Timesteps of all frames in the file (validates every frame).
std::vector<long> list_dump_timesteps(const std::string& path);

/// Writes particles as a one-frame dump with columns `id type x y z radius` (tests, examples); PATH.part + rename.
void write_liggghts_dump(const std::string& path, const Particles& particles, long timestep);
/// The text of that dump (for outputs published together, dd::io::OutputSet).
std::string liggghts_dump_text(const Particles& particles, long timestep);

/// True if the file's first non-empty line is "ITEM: TIMESTEP".
bool looks_like_liggghts_dump(const std::string& path);

}  // namespace dd::postproc
