#include "partgrasp/engine/depth_png.hpp"

#include <algorithm>
#include <cstring>
#include <limits>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "partgrasp/engine/atomic_file.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"

namespace partgrasp {

namespace {

std::uint32_t big_endian_u32(const std::string& bytes, std::size_t at) {
  return std::uint32_t(std::uint8_t(bytes[at])) << 24 |
         std::uint32_t(std::uint8_t(bytes[at + 1])) << 16 |
         std::uint32_t(std::uint8_t(bytes[at + 2])) << 8 |
         std::uint32_t(std::uint8_t(bytes[at + 3]));
}

// The PNG signature and IHDR chunk (PNG spec §5.2, §11.2.2), checked before any decoder sees the
// data: a 16-bit grey image whose size the file could hold.
void check_png_header(const std::string& bytes, const std::string& name) {
  static constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (bytes.empty()) throw ParseError(name, 0, "empty file, expected a 16-bit PNG");
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kSignature, 8) != 0)
    throw ParseError(name, 0, "not a PNG file (no PNG signature), expected a 16-bit PNG");
  // 8 signature + 4 length + 4 type + 13 data + 4 CRC.
  if (bytes.size() < 33) throw ParseError(name, 0, "truncated PNG header");
  if (big_endian_u32(bytes, 8) != 13 || bytes.compare(12, 4, "IHDR") != 0)
    throw ParseError(name, 0, "bad IHDR: the first chunk must be a 13-byte IHDR");
  const std::uint32_t width = big_endian_u32(bytes, 16), height = big_endian_u32(bytes, 20);
  if (width == 0 || height == 0 || width > 0x7FFFFFFFu || height > 0x7FFFFFFFu)
    throw ParseError(name, 0,
                     "bad IHDR: size " + std::to_string(width) + " x " + std::to_string(height) +
                         ", expected 1 .. 2^31 - 1 each");
  const int bits = std::uint8_t(bytes[24]), colour = std::uint8_t(bytes[25]);
  const int channels = colour == 2 ? 3 : colour == 4 ? 2 : colour == 6 ? 4 : 1;
  if (bits != 16 || colour != 0)
    throw ParseError(name, 0,
                     "expected a 16-bit single-channel image, got " + std::to_string(bits) +
                         "-bit with " + std::to_string(channels) + " channel(s)");
  // Deflate expands at most 1032:1, so W·H·2 bytes of pixels (plus a filter byte per row) need
  // a file of at least that / 1032 bytes.
  const double raw = double(width) * double(height) * 2.0 + double(height);
  if (raw > 1032.0 * double(bytes.size()) + 65536.0)
    throw ParseError(name, 0,
                     std::to_string(width) + " x " + std::to_string(height) +
                         " pixels cannot come from a file of " + std::to_string(bytes.size()) +
                         " bytes");
}

}  // namespace

DepthImage16 read_depth_png(const std::filesystem::path& path) {
  // Through read_file_bytes so that a missing file gets the same "cannot open" as every reader.
  const std::string bytes = read_file_bytes(path);
  // Found by fuzzing (tests/data/fuzz-regressions/depth_png/): OpenCV throws cv::Exception for
  // an empty buffer, and its decoders allocate whatever a header claims (600 MB for 52 bytes).
  check_png_header(bytes, path.string());
  if (bytes.size() > std::size_t(std::numeric_limits<int>::max()))
    throw ParseError(path.string(), 0, "file of more than 2 GiB, expected a depth image");
  const cv::Mat raw(1, int(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data()));
  // IMREAD_UNCHANGED keeps bit depth and channel count, so a wrong file is reported, not
  // silently converted (IMREAD_ANYDEPTH alone would fold RGB into grey).
  cv::Mat img;
  try {
    img = cv::imdecode(raw, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw ParseError(path.string(), 0, std::string("cannot decode as an image: ") + e.what());
  }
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
