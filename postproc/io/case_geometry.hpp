#pragma once
/// Apparatus geometry from a case file (`[apparatus]` table, docs/coordinates-and-run-file.md).
/// The parser is the solver's dd::load_apparatus_geometry (solver/case/case_file.hpp); until that is on this
/// branch, postproc/io/case_geometry_fallback.cpp provides the same function (CMake picks one).
#include <string>

#include "solver/geometry/apparatus_geometry.hpp"

#if defined(DD_HAVE_SOLVER_CASE)
#include "solver/case/case_file.hpp"
#else
namespace dd {
/// Reads the `[apparatus]` table of a case file (metres). Temporary fallback of the solver's function.
ApparatusGeometry load_apparatus_geometry(const std::string& case_path);
}  // namespace dd
#endif

namespace dd::postproc {

/// dd::load_apparatus_geometry with postproc's error types: IoError if the file cannot be read, InputError
/// (naming the file) for anything the parser rejects.
ApparatusGeometry load_case_geometry(const std::string& case_path);

}  // namespace dd::postproc
