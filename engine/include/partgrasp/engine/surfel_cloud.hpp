// SurfelCloud: the point data every stage shares (architecture.md §3).
//
// A surfel is an oriented disc: centre p (metres), unit normal n and radius r > 0.
// Storage is a structure of arrays so kernels, Embree and OpenGL read each attribute as one
// contiguous block. Optional attributes are either empty or hold one entry per surfel.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace partgrasp {

// Part label names by dense index, with the RGB colour that encodes each label in files
// (the reference's convention, spec §1.1). White (255,255,255) is never a label colour.
struct LabelSet {
  struct Entry {
    std::string name;
    std::uint8_t rgb[3] = {0, 0, 0};
  };
  std::vector<Entry> entries;

  int size() const { return static_cast<int>(entries.size()); }
  bool empty() const { return entries.empty(); }
  // The index of `name`, or -1.
  int find(std::string_view name) const;
  // The index of the label with this colour, or -1.
  int find_color(std::uint8_t r, std::uint8_t g, std::uint8_t b) const;
  // Adds a label; its colour comes from default_label_color(index) unless given.
  int add(std::string name);
  int add(std::string name, std::uint8_t r, std::uint8_t g, std::uint8_t b);
};

// A fixed, well-separated colour for label index i (never white, never near-white).
void default_label_color(int index, std::uint8_t rgb[3]);

struct SurfelCloud {
  std::vector<float> positions;      // 3N, x y z interleaved per surfel, metres
  std::vector<float> normals;        // 3N, unit length
  std::vector<float> radii;          // N, metres, > 0
  std::vector<std::int32_t> labels;  // empty or N; -1 = no label
  std::vector<std::uint8_t> colors;  // empty or 3N, RGB
  LabelSet label_set;                // names of the label indices used in `labels`

  std::size_t size() const { return radii.size(); }
  bool empty() const { return radii.empty(); }
  bool has_labels() const { return !labels.empty(); }
  bool has_colors() const { return !colors.empty(); }

  void reserve(std::size_t n);
  void resize(std::size_t n);
  // Appends one surfel; a label or colour only if the cloud already has (or starts with) them.
  void push_back(const Eigen::Vector3f& p, const Eigen::Vector3f& n, float r);

  // Zero-copy views of the planes (valid until the cloud is resized).
  Eigen::Map<const Eigen::Matrix<float, 3, Eigen::Dynamic>> position_matrix() const;
  Eigen::Map<const Eigen::Matrix<float, 3, Eigen::Dynamic>> normal_matrix() const;
  Eigen::Map<Eigen::Matrix<float, 3, Eigen::Dynamic>> position_matrix();
  Eigen::Map<Eigen::Matrix<float, 3, Eigen::Dynamic>> normal_matrix();

  Eigen::Vector3f position(std::size_t i) const {
    return {positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]};
  }
  Eigen::Vector3f normal(std::size_t i) const {
    return {normals[3 * i], normals[3 * i + 1], normals[3 * i + 2]};
  }
};

// Checks the invariants every consumer relies on and throws InvalidInput naming the first
// offending surfel: plane sizes agree, positions and normals finite, normals of unit length
// (within 1e-3), radii finite and > 0, labels in [-1, label_set.size()) when label_set is not
// empty. `what` names the cloud in the message (a file name, "scene", ...).
void validate(const SurfelCloud& cloud, std::string_view what = "cloud");

// The surfels with keep[i] != 0, in order, with all their attributes and the label set.
// Throws InvalidInput when keep.size() != cloud.size().
SurfelCloud select_surfels(const SurfelCloud& cloud, std::span<const std::uint8_t> keep);

// Axis-aligned bounds of the positions. Throws InvalidInput on an empty cloud.
struct Aabb {
  Eigen::Vector3f min, max;
  Eigen::Vector3f centre() const { return 0.5f * (min + max); }
  float half_diagonal() const { return 0.5f * (max - min).norm(); }
};
Aabb bounds(const SurfelCloud& cloud);

// Centroid of the positions (double accumulation). Throws InvalidInput on an empty cloud.
Eigen::Vector3f centroid(const SurfelCloud& cloud);

}  // namespace partgrasp
