#include "postproc/errors.hpp"

namespace dd::postproc {

namespace {
std::string compose(const std::string& file, const std::string& problem, long line) {
  std::string where = file.empty() ? std::string("<input>") : file;
  if (line > 0) where += ":" + std::to_string(line);
  return where + ": " + problem;
}
}  // namespace

Error::Error(const std::string& file, const std::string& problem, long line)
    : std::runtime_error(compose(file, problem, line)), file_(file), problem_(problem), line_(line) {}

}  // namespace dd::postproc
