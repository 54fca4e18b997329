#pragma once
/// The dem-iso figures (PNG and SVG, off-screen with cairo): per CED, one filled-contour plot per observable
/// and opening with its band hatched, and the overlap plot of all bands, the arching region and the best point.
#include <string>
#include <vector>

#include "calib/surface/iso.hpp"

namespace dd::io {
class OutputSet;
}

namespace dd::calib {

/// File stem for one CED: "ced700000" (AED appended as "_aed..." when it differs from CED).
std::string ced_stem(const CedResult& c);

/// Contour plot of one response; writes base.png and base.svg.
void plot_response(const ResponseResult& rr, const CedResult& c, const Field& f, const std::string& base,
                   dd::io::OutputSet* outputs = nullptr);
/// Overlap plot of one CED; writes base.png and base.svg.
void plot_overlap(const CedResult& c, const Field& f, const std::string& base, dd::io::OutputSet* outputs = nullptr);
/// All figures of a result into `dir`; returns the stems written (without extension). With `outputs`, the files
/// are only staged there (dd::io::OutputSet: published together with the report when the caller commits).
std::vector<std::string> plot_all(const IsoResult& r, const std::string& dir, dd::io::OutputSet* outputs = nullptr);

}  // namespace dd::calib
