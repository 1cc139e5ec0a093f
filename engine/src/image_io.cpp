#include "partgrasp/engine/image_io.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "partgrasp/engine/atomic_file.hpp"
#include "partgrasp/engine/error.hpp"

namespace partgrasp {

RgbImage color_view(const ImageBatch& batch, int view, ViewColoring coloring,
                    const LabelSet& labels) {
  if (view < 0 || view >= batch.views)
    throw InvalidInput("color_view: view " + std::to_string(view) + ", expected 0.." +
                       std::to_string(batch.views - 1));
  RgbImage img(batch.width, batch.height, 255);
  const MaskView mask = batch.mask_view(view);
  const auto index = batch.index_view(view);
  const auto depth = batch.depth_view(view);
  const auto label = batch.label_view(view);

  float zmin = std::numeric_limits<float>::infinity(), zmax = -zmin;
  if (coloring == ViewColoring::depth)
    for (float z : depth)
      if (std::isfinite(z)) zmin = std::min(zmin, z), zmax = std::max(zmax, z);

  for (int r = 0; r < batch.height; ++r) {
    for (int c = 0; c < batch.width; ++c) {
      if (!mask.at(r, c)) continue;
      const std::size_t i = std::size_t(r) * batch.width + c;
      std::uint8_t* px = img.at(r, c);
      switch (coloring) {
        case ViewColoring::mask:
          px[0] = px[1] = px[2] = 0;
          break;
        case ViewColoring::label: {
          const int l = label.empty() ? -1 : label[i];
          if (l < 0) {
            px[0] = px[1] = px[2] = 128;
          } else if (l < labels.size()) {
            std::copy_n(labels.entries[l].rgb, 3, px);
          } else {
            default_label_color(l, px);
          }
          break;
        }
        case ViewColoring::index: {
          // Knuth multiplicative hash: neighbouring indices get distant colours.
          const std::uint32_t h = std::uint32_t(index[i]) * 2654435761u;
          px[0] = 40 + (h >> 24) % 180;
          px[1] = 40 + (h >> 16) % 180;
          px[2] = 40 + (h >> 8) % 180;
          break;
        }
        case ViewColoring::depth: {
          const float s = zmax > zmin ? (depth[i] - zmin) / (zmax - zmin) : 0.f;
          px[0] = px[1] = px[2] = static_cast<std::uint8_t>(230 - 200 * s);
          break;
        }
      }
    }
  }
  return img;
}

RgbImage contact_sheet(std::span<const RgbImage> images, int columns) {
  if (images.empty()) return {};
  if (columns <= 0) throw InvalidInput("contact_sheet: columns must be > 0");
  const int w = images[0].width, h = images[0].height, gap = 2;
  for (std::size_t i = 1; i < images.size(); ++i)
    if (images[i].width != w || images[i].height != h)
      throw InvalidInput("contact_sheet: image " + std::to_string(i) + " differs in size");
  const int n = static_cast<int>(images.size());
  const int cols = std::min(columns, n), rows = (n + cols - 1) / cols;
  RgbImage sheet(cols * w + (cols + 1) * gap, rows * h + (rows + 1) * gap, 160);
  for (int k = 0; k < n; ++k) {
    const int r0 = gap + (k / cols) * (h + gap), c0 = gap + (k % cols) * (w + gap);
    for (int r = 0; r < h; ++r) std::copy_n(images[k].at(r, 0), 3 * w, sheet.at(r0 + r, c0));
  }
  return sheet;
}

void write_png(const std::filesystem::path& path, const RgbImage& image) {
  if (image.width <= 0 || image.height <= 0)
    throw InvalidInput(path.string() + ": cannot write an empty image");
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  std::vector<std::uint8_t> bytes;
  // Level 9: these are pictures for people and docs, small files matter more than a few ms.
  if (!cv::imencode(".png", bgr, bytes, {cv::IMWRITE_PNG_COMPRESSION, 9}))
    throw Error(path.string() + ": PNG encoding failed");
  write_file_atomically(path, {reinterpret_cast<const char*>(bytes.data()), bytes.size()});
}

RgbImage read_png(const std::filesystem::path& path) {
  // OpenCV says only "empty" for both a missing file and one it cannot decode: tell them apart.
  if (!std::ifstream(path, std::ios::binary))
    throw ParseError(path.string(), 0, "cannot open: no such file, or not readable");
  cv::Mat bgr;
  try {
    bgr = cv::imread(path.string(), cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    throw ParseError(path.string(), 0, std::string("cannot read as an image: ") + e.what());
  }
  if (bgr.empty())
    throw ParseError(path.string(), 0,
                     "cannot read as an image, expected a PNG (or another format OpenCV decodes)");
  RgbImage img(bgr.cols, bgr.rows);
  cv::Mat rgb(bgr.rows, bgr.cols, CV_8UC3, img.rgb.data());
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return img;
}

}  // namespace partgrasp
