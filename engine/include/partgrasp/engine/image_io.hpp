// Images for people: colouring projections, contact sheets, PNG files (OpenCV in the .cpp).
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "partgrasp/engine/image_batch.hpp"
#include "partgrasp/engine/surfel_cloud.hpp"

namespace partgrasp {

// An 8-bit RGB image, row-major, 3 bytes per pixel.
struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;

  RgbImage() = default;
  RgbImage(int w, int h, std::uint8_t fill = 255) : width(w), height(h), rgb(3 * w * h, fill) {}
  std::uint8_t* at(int row, int col) { return rgb.data() + 3 * (std::size_t(row) * width + col); }
  const std::uint8_t* at(int row, int col) const {
    return rgb.data() + 3 * (std::size_t(row) * width + col);
  }
};

enum class ViewColoring {
  mask,   // object black on white (the reference's mask PNGs)
  label,  // label colours from the LabelSet, grey for unlabelled, white background
  index,  // a pseudo-colour per surfel index, white background
  depth,  // near bright, far dark, white background
};

// One view of a batch as a picture. `labels` gives the colours for ViewColoring::label (may be
// empty: default_label_color is used).
RgbImage color_view(const ImageBatch& batch, int view, ViewColoring coloring,
                    const LabelSet& labels = {});

// Tiles images of one size into a grid `columns` wide with a 2-pixel grey gutter.
RgbImage contact_sheet(std::span<const RgbImage> images, int columns);

// Writes a PNG atomically (temporary name, then rename). Throws Error naming the path.
void write_png(const std::filesystem::path& path, const RgbImage& image);
// Reads a PNG (or any format OpenCV reads) as RGB. Throws ParseError naming the path.
RgbImage read_png(const std::filesystem::path& path);

}  // namespace partgrasp
