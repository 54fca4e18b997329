#include "postproc/io/case_geometry.hpp"

#include <fstream>

#include "postproc/errors.hpp"

namespace dd::postproc {

ApparatusGeometry load_case_geometry(const std::string& case_path) {
  if (!std::ifstream(case_path)) throw IoError(case_path, "cannot open case file");
  try {
    return dd::load_apparatus_geometry(case_path);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(case_path, e.what());
  }
}

}  // namespace dd::postproc
