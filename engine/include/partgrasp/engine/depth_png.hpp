// 16-bit single-channel PNG files, the container of recorded depth (TUM RGB-D, OpenNI tools):
// raw sensor units per pixel, 0 = no measurement. The scale from units to metres belongs to the
// dataset (TUM: 5000 per metre), so it is not applied here (pipeline/scan/depth_folder.hpp).
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

namespace partgrasp {

// A W x H image of 16-bit values, row-major (pixel (row, col) at row * width + col).
struct DepthImage16 {
  int width = 0;
  int height = 0;
  std::vector<std::uint16_t> values;
};

// Reads a PNG that holds exactly one 16-bit channel. Its header (signature and IHDR) is checked
// here before OpenCV decodes it, so that a small file cannot make the decoder allocate what its
// header claims. Throws ParseError(path, 0, ...): "cannot open" for a missing or unreadable file,
// "empty file" / "not a PNG file" / "truncated PNG header" / "bad IHDR" for bytes that are no
// PNG, "expected a 16-bit single-channel image, got <bits>-bit with <C> channel(s)" for e.g. an
// 8-bit or RGB PNG, "<W> x <H> pixels cannot come from a file of <N> bytes" when the header
// claims more than deflate can expand the file to (1032:1), "cannot decode as an image" for
// damaged image data.
DepthImage16 read_depth_png(const std::filesystem::path& path);

// Writes the image as a 16-bit grey PNG, atomically (engine/atomic_file.hpp). Throws
// InvalidInput for a non-positive size or values.size() != width * height, Error when encoding
// or writing fails.
void write_depth_png(const std::filesystem::path& path, const DepthImage16& image);

}  // namespace partgrasp
