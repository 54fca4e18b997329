#pragma once
/// Material / background segmentation of a photo region.
#include <string>

#include <opencv2/core.hpp>

namespace dd::postproc {

/// Which cue separates material from background.
enum class SegmentFeature {
  texture,  ///< local coefficient of variation (std / mean): wet sand is grainy, walls and sky are smooth;
            ///< independent of uneven illumination because it is a ratio
  dark,     ///< material darker than the background (drum images)
  bright    ///< material brighter than the background
};

struct SegmentOptions {
  SegmentFeature feature = SegmentFeature::texture;
  int texture_window_px = 7;      ///< window of the local mean/std (texture feature)
  int smooth_px = 9;              ///< box smoothing of the feature before thresholding
  int open_px = 5;                ///< morphological opening: removes speckle, thin lines, loose grains
  int close_px = 9;               ///< morphological closing: fills reflections and pores inside the material
  double min_area_px = 600.0;     ///< connected material pieces smaller than this are dropped
  double min_texture_ratio = 2.0; ///< texture: material/background class-mean ratio needed
  double min_intensity_gap = 30;  ///< dark/bright: class-mean difference needed, grey levels
  double min_fraction = 0.005;    ///< material must cover at least this fraction of the valid region
};

/// Segments material (255) from background (0) inside `valid` (8-bit mask, 255 = analyse) using a two-class Otsu
/// threshold of the chosen feature computed over the valid pixels only. Throws NoMaterialError (naming `source`)
/// if the two classes are not distinct or the material covers almost nothing.
cv::Mat segment_material(const cv::Mat& bgr, const cv::Mat& valid, const SegmentOptions& options,
                         const std::string& source);

/// Replaces strongly coloured pixels (drawn annotations: lines, circles, text on a grey image) by the mean of their
/// uncoloured neighbourhood. Returns the cleaned image; `annotation_mask` (optional) receives the replaced pixels.
cv::Mat remove_colour_annotations(const cv::Mat& bgr, cv::Mat* annotation_mask = nullptr);

}  // namespace dd::postproc
