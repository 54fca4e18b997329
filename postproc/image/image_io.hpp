#pragma once
/// Loading photos (PNG, JPEG, BMP) with checks for empty and truncated files; atomic image writing.
#include <string>

#include <opencv2/core.hpp>

namespace dd::postproc {

/// Loads an image as 8-bit BGR. IoError if it cannot be opened; InputError if it is empty, truncated, of an
/// unknown format or cannot be decoded.
cv::Mat load_image(const std::string& path);

/// Writes an image (format from the extension; JPEG at `jpeg_quality`) atomically; IoError on failure.
void save_image(const std::string& path, const cv::Mat& image, int jpeg_quality = 92);
/// The bytes save_image would write (format from the extension of `path`); IoError if it cannot be encoded.
std::string encode_image(const std::string& path, const cv::Mat& image, int jpeg_quality = 92);

/// True if the extension is one of .png .jpg .jpeg .bmp (case-insensitive).
bool has_image_extension(const std::string& path);

}  // namespace dd::postproc
