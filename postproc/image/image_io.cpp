#include "postproc/image/image_io.hpp"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "postproc/errors.hpp"
#include "postproc/io/atomic_write.hpp"

namespace dd::postproc {

namespace {

std::string lower_ext(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

/// Checks the container for truncation: PNG must end with IEND, JPEG with the EOI marker, BMP must be as long as
/// its header says.
void check_complete(const std::vector<unsigned char>& b, const std::string& path) {
  auto starts = [&](std::initializer_list<unsigned char> sig) {
    return b.size() >= sig.size() && std::equal(sig.begin(), sig.end(), b.begin());
  };
  if (starts({0x89, 'P', 'N', 'G'})) {
    const std::string tail(b.end() - std::min<std::size_t>(b.size(), 16), b.end());
    if (tail.find("IEND") == std::string::npos) throw InputError(path, "truncated PNG (no IEND chunk)");
  } else if (starts({0xFF, 0xD8})) {
    const std::size_t from = b.size() > 64 ? b.size() - 64 : 0;
    bool eoi = false;
    for (std::size_t i = from; i + 1 < b.size(); ++i) eoi = eoi || (b[i] == 0xFF && b[i + 1] == 0xD9);
    if (!eoi) throw InputError(path, "truncated JPEG (no end-of-image marker)");
  } else if (starts({'B', 'M'})) {
    if (b.size() < 54) throw InputError(path, "truncated BMP header");
    const std::uint32_t declared = b[2] | (b[3] << 8) | (b[4] << 16) | (static_cast<std::uint32_t>(b[5]) << 24);
    if (declared > b.size()) throw InputError(path, "truncated BMP (header says " + std::to_string(declared) +
                                                        " bytes, file has " + std::to_string(b.size()) + ")");
  } else {
    throw InputError(path, "not a PNG, JPEG or BMP image");
  }
}

}  // namespace

bool has_image_extension(const std::string& path) {
  const std::string e = lower_ext(path);
  return e == ".png" || e == ".jpg" || e == ".jpeg" || e == ".bmp";
}

cv::Mat load_image(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path, "cannot open image");
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw InputError(path, "not a regular file (a device or pipe cannot be an image)");
  std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.empty()) throw InputError(path, "empty image file (0 bytes)");
  check_complete(bytes, path);
  cv::Mat img = cv::imdecode(bytes, cv::IMREAD_COLOR);
  if (img.empty()) throw InputError(path, "image cannot be decoded (corrupt data)");
  return img;
}

void save_image(const std::string& path, const cv::Mat& image, int jpeg_quality) {
  write_text_atomic(path, encode_image(path, image, jpeg_quality));
}

std::string encode_image(const std::string& path, const cv::Mat& image, int jpeg_quality) {
  std::vector<int> params;
  const std::string e = lower_ext(path);
  if (e == ".jpg" || e == ".jpeg") params = {cv::IMWRITE_JPEG_QUALITY, jpeg_quality};
  if (e == ".png") params = {cv::IMWRITE_PNG_COMPRESSION, 9};
  // Encoded in memory, written by the checked writer: OpenCV's own file output does not report a full disk.
  std::vector<unsigned char> buf;
  bool ok = false;
  try {
    ok = !e.empty() && cv::imencode(e, image, buf, params);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok) throw IoError(path, "cannot write image (cannot encode it as " + (e.empty() ? std::string("?") : e) + ")");
  return std::string(buf.begin(), buf.end());
}

}  // namespace dd::postproc
