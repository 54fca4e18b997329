#include "postproc/errors.hpp"

namespace dd::postproc {

std::string Error::compose(const std::string& file, const std::string& problem, long line) {
  std::string where = file.empty() ? std::string("<input>") : file;
  if (line > 0) where += ":" + std::to_string(line);
  return where + ": " + problem;
}

Error::Error(const std::string& file, const std::string& problem, long line)
    : file_(file), problem_(problem), line_(line) {}

}  // namespace dd::postproc
