#include "partgrasp/engine/mesh_to_surfels.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include <pcl/kdtree/kdtree_flann.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <Eigen/Geometry>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/pcl_convert.hpp"
#include "partgrasp/engine/random.hpp"

namespace partgrasp {
namespace {

Eigen::Vector3d corner(const TriMesh& mesh, std::int32_t face, int k) {
  return mesh.vertices[mesh.faces[face][k]].cast<double>();
}

}  // namespace

SurfelCloud vertex_surfels(const TriMesh& mesh, float radius) {
  validate(mesh);
  if (!std::isfinite(radius) || !(radius > 0.f))
    throw InvalidInput("vertex_surfels: radius " + std::to_string(radius) + " m, expected > 0");
  const std::vector<Eigen::Vector3f> normals = vertex_normals(mesh);
  const std::size_t n = mesh.vertices.size();

  SurfelCloud cloud;
  cloud.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    cloud.position_matrix().col(Eigen::Index(i)) = mesh.vertices[i];
    cloud.normal_matrix().col(Eigen::Index(i)) = normals[i];
    cloud.radii[i] = radius;
  }
  if (!mesh.vertex_labels.empty())
    cloud.labels = mesh.vertex_labels;
  else if (!mesh.face_labels.empty())
    cloud.labels = vertex_labels_from_faces(mesh);  // spec §1.2: largest incident area
  cloud.colors = mesh.vertex_colors;
  cloud.label_set = mesh.label_set;
  return cloud;
}

SurfelSamples sample_surfels_with_faces(const TriMesh& mesh, std::size_t count, std::uint64_t seed,
                                        float kappa) {
  validate(mesh);
  if (count == 0) throw InvalidInput("sample_surfels: count 0, expected at least one sample");
  if (!std::isfinite(kappa) || !(kappa > 0.f))
    throw InvalidInput("sample_surfels: kappa " + std::to_string(kappa) + ", expected > 0");

  // Cumulative area table; zero-area faces add an empty interval and are never drawn.
  const std::size_t F = mesh.faces.size();
  std::vector<double> cumulative(F);
  std::vector<Eigen::Vector3f> face_normal(F);
  double total = 0.0;
  std::int32_t last_positive = -1;
  for (std::size_t f = 0; f < F; ++f) {
    const auto fi = static_cast<std::int32_t>(f);
    const Eigen::Vector3d cross = (corner(mesh, fi, 1) - corner(mesh, fi, 0))
                                      .cross(corner(mesh, fi, 2) - corner(mesh, fi, 0));
    const double area = 0.5 * cross.norm();
    total += area;
    cumulative[f] = total;
    if (area > 0.0) {
      last_positive = fi;
      face_normal[f] = cross.normalized().cast<float>();
    }
  }
  if (!(total > 0.0) || last_positive < 0)
    throw InvalidInput(
        "sample_surfels: the mesh has zero surface area, expected some "
        "non-degenerate faces");

  SurfelSamples out;
  SurfelCloud& cloud = out.cloud;
  cloud.resize(count);
  out.faces.resize(count);
  const bool face_labelled = !mesh.face_labels.empty();
  const bool vertex_labelled = !face_labelled && !mesh.vertex_labels.empty();
  const bool coloured = !mesh.vertex_colors.empty();
  if (face_labelled || vertex_labelled) cloud.labels.resize(count);
  if (coloured) cloud.colors.resize(3 * count);
  cloud.label_set = mesh.label_set;

  // spec §1.2: r = κ·sqrt(A_total / (π M)).
  const float radius =
      static_cast<float>(kappa * std::sqrt(total / (std::numbers::pi * double(count))));

  auto draw = [&](std::size_t i) {
    SplitMix64 random(seed, i);
    // Face with probability area / total: the first face whose cumulative area exceeds x.
    const double x = random.uniform() * total;
    auto face = static_cast<std::int32_t>(
        std::upper_bound(cumulative.begin(), cumulative.end(), x) - cumulative.begin());
    if (face >= static_cast<std::int32_t>(F)) face = last_positive;  // x rounded up to total
    // Uniform point on the triangle: with s = sqrt(u1), the weights (1 − s, s(1 − u2), s·u2).
    const double s = std::sqrt(random.uniform()), u2 = random.uniform();
    const double w[3] = {1.0 - s, s * (1.0 - u2), s * u2};
    const Eigen::Vector3d p =
        w[0] * corner(mesh, face, 0) + w[1] * corner(mesh, face, 1) + w[2] * corner(mesh, face, 2);

    out.faces[i] = face;
    cloud.position_matrix().col(Eigen::Index(i)) = p.cast<float>();
    cloud.normal_matrix().col(Eigen::Index(i)) = face_normal[face];
    cloud.radii[i] = radius;
    const auto& f = mesh.faces[face];
    if (face_labelled) {
      cloud.labels[i] = mesh.face_labels[face];
    } else if (vertex_labelled) {
      const int dominant = w[0] >= w[1] && w[0] >= w[2] ? 0 : (w[1] >= w[2] ? 1 : 2);
      cloud.labels[i] = mesh.vertex_labels[f[dominant]];
    }
    if (!coloured) return;
    for (int c = 0; c < 3; ++c) {
      double v = 0.0;
      for (int k = 0; k < 3; ++k) v += w[k] * mesh.vertex_colors[3 * f[k] + c];
      cloud.colors[3 * i + c] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0l, 255l));
    }
  };
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      for (std::size_t i = range.begin(); i != range.end(); ++i) draw(i);
                    });
  return out;
}

SurfelCloud sample_surfels(const TriMesh& mesh, std::size_t count, std::uint64_t seed,
                           float kappa) {
  return sample_surfels_with_faces(mesh, count, seed, kappa).cloud;
}

std::vector<std::int32_t> labels_to_vertices_nearest(const TriMesh& mesh,
                                                     const SurfelCloud& samples) {
  validate(mesh);
  if (samples.empty()) throw InvalidInput("labels_to_vertices_nearest: the sample cloud is empty");
  if (samples.labels.size() != samples.size())
    throw InvalidInput("labels_to_vertices_nearest: the samples carry " +
                       std::to_string(samples.labels.size()) +
                       " labels, expected one per sample (" + std::to_string(samples.size()) + ")");
  for (std::size_t i = 0; i < samples.size(); ++i)
    if (!samples.position(i).allFinite())
      throw InvalidInput("labels_to_vertices_nearest: sample " + std::to_string(i) +
                         ": position is not finite");

  pcl::KdTreeFLANN<pcl::PointXYZ> tree;  // exact single-index tree: nearest is the true nearest
  tree.setInputCloud(pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>(to_pcl_xyz(samples)));

  std::vector<std::int32_t> labels(mesh.vertices.size(), -1);
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, mesh.vertices.size()),
      [&](const tbb::blocked_range<std::size_t>& range) {
        pcl::Indices nearest(1);
        std::vector<float> sq_distance(1);
        for (std::size_t v = range.begin(); v != range.end(); ++v) {
          const Eigen::Vector3f& p = mesh.vertices[v];
          if (tree.nearestKSearch(pcl::PointXYZ(p.x(), p.y(), p.z()), 1, nearest, sq_distance) > 0)
            labels[v] = samples.labels[nearest[0]];
        }
      });
  return labels;
}

}  // namespace partgrasp
