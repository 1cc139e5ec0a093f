#include "partgrasp/engine/depth_png.hpp"

#include <algorithm>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "partgrasp/engine/atomic_file.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"

namespace partgrasp {

DepthImage16 read_depth_png(const std::filesystem::path& path) {
  // Through read_file_bytes so that a missing file gets the same "cannot open" as every reader.
  const std::string bytes = read_file_bytes(path);
  const cv::Mat raw(1, int(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data()));
  // IMREAD_UNCHANGED keeps bit depth and channel count, so a wrong file is reported, not
  // silently converted (IMREAD_ANYDEPTH alone would fold RGB into grey).
  const cv::Mat img = cv::imdecode(raw, cv::IMREAD_UNCHANGED);
  if (img.empty()) throw ParseError(path.string(), 0, "cannot decode as an image");
  if (img.depth() != CV_16U || img.channels() != 1) {
    const int bits = img.depth() == CV_8U || img.depth() == CV_8S     ? 8
                     : img.depth() == CV_16U || img.depth() == CV_16S ? 16
                     : img.depth() == CV_64F                          ? 64
                                                                      : 32;
    throw ParseError(path.string(), 0,
                     "expected a 16-bit single-channel image, got " + std::to_string(bits) +
                         "-bit with " + std::to_string(img.channels()) + " channel(s)");
  }
  DepthImage16 out;
  out.width = img.cols;
  out.height = img.rows;
  out.values.resize(std::size_t(img.cols) * img.rows);
  for (int r = 0; r < img.rows; ++r) {
    const auto* row = img.ptr<std::uint16_t>(r);
    std::copy_n(row, img.cols, out.values.begin() + std::ptrdiff_t(r) * img.cols);
  }
  return out;
}

void write_depth_png(const std::filesystem::path& path, const DepthImage16& image) {
  if (image.width <= 0 || image.height <= 0)
    throw InvalidInput(path.string() + ": depth image size " + std::to_string(image.width) + "x" +
                       std::to_string(image.height) + ", expected positive");
  if (image.values.size() != std::size_t(image.width) * image.height)
    throw InvalidInput(path.string() + ": depth image has " + std::to_string(image.values.size()) +
                       " values, expected width * height = " +
                       std::to_string(std::size_t(image.width) * image.height));
  const cv::Mat img(image.height, image.width, CV_16UC1,
                    const_cast<std::uint16_t*>(image.values.data()));
  std::vector<std::uint8_t> bytes;
  // Level 1: depth folders hold hundreds of frames; speed matters more than a few per cent.
  if (!cv::imencode(".png", img, bytes, {cv::IMWRITE_PNG_COMPRESSION, 1}))
    throw Error(path.string() + ": PNG encoding failed");
  write_file_atomically(path, {reinterpret_cast<const char*>(bytes.data()), bytes.size()});
}

}  // namespace partgrasp
