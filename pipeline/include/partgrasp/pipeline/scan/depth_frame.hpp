// One depth image with its sensor pose: what a scan (simulated or recorded) hands to perception.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "partgrasp/engine/camera.hpp"

namespace partgrasp {

struct DepthFrame {
  // Intrinsics and X_WC, world from sensor, in the OpenCV convention (x right, y down, z forward).
  Camera camera;
  // W × H, row-major (pixel (row, col) at row * W + col): metres along the sensor's z axis;
  // 0 = no return (out of range, dropout, nothing there), as in 16-bit depth PNGs.
  std::vector<float> depth;
  // Ground truth of a simulated frame, empty for recorded data. Per pixel: the index of the
  // scene object the ray hit (into Scene::objects; -1 for the table, nothing, or no return), and
  // that object's part label (-1 where object is -1).
  std::vector<std::int32_t> object, part;

  int width() const { return camera.K.width; }
  int height() const { return camera.K.height; }
  std::size_t pixels() const { return std::size_t(width()) * std::size_t(height()); }
  bool has_truth() const { return !object.empty(); }
  float at(int row, int col) const { return depth[std::size_t(row) * width() + col]; }
};

}  // namespace partgrasp
