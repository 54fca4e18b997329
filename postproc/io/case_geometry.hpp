#pragma once
/// Apparatus geometry from a case file (`[apparatus]` table, docs/coordinates-and-run-file.md).
/// The parser is the solver's dd::load_apparatus_geometry (solver/case/case_file.hpp).
#include <string>

#include "solver/geometry/apparatus_geometry.hpp"

#include "solver/case/case_file.hpp"  // dd::load_apparatus_geometry (target dd_solver)

namespace dd::postproc {

/// dd::load_apparatus_geometry with postproc's error types: IoError if the file cannot be read, InputError
/// (naming the file) for anything the parser rejects.
ApparatusGeometry load_case_geometry(const std::string& case_path);

}  // namespace dd::postproc
