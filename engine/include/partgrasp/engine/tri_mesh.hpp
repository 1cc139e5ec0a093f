// TriMesh: an indexed triangle mesh with optional per-face and per-vertex part labels.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "partgrasp/engine/surfel_cloud.hpp"

namespace partgrasp {

struct TriMesh {
  std::vector<Eigen::Vector3f> vertices;           // metres (or the file's units)
  std::vector<std::array<std::int32_t, 3>> faces;  // 0-based vertex indices
  std::vector<std::int32_t> face_labels;           // empty or one per face; -1 = none
  std::vector<std::int32_t> vertex_labels;         // empty or one per vertex; -1 = none
  std::vector<std::uint8_t> vertex_colors;         // empty or 3 per vertex
  LabelSet label_set;

  std::size_t num_vertices() const { return vertices.size(); }
  std::size_t num_faces() const { return faces.size(); }
};

// Throws InvalidInput naming the first bad element: a non-finite vertex, a face index out of
// [0, V), label arrays of the wrong size, labels out of range of label_set (when not empty).
void validate(const TriMesh& mesh, std::string_view what = "mesh");

// Area-weighted vertex normals (spec §1.2): the normalised sum of incident face normals times
// face area; a vertex with no (non-degenerate) incident face gets (0, 0, 1).
std::vector<Eigen::Vector3f> vertex_normals(const TriMesh& mesh);

// Per-vertex labels from per-face labels (spec §1.2): the label covering the largest incident
// face area; ties go to the lower label index; a vertex with no labelled face gets -1.
std::vector<std::int32_t> vertex_labels_from_faces(const TriMesh& mesh);

}  // namespace partgrasp
