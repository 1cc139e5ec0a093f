#include "partgrasp/engine/normalize.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "partgrasp/engine/error.hpp"

namespace partgrasp {
namespace {

void check_similarity(const Similarity& s, const char* fn) {
  if (!std::isfinite(s.scale) || !(s.scale > 0.f))
    throw InvalidInput(std::string(fn) + ": scale " + std::to_string(s.scale) +
                       ", expected a finite value > 0");
  if (!s.translation.allFinite())
    throw InvalidInput(std::string(fn) + ": the translation is not finite");
}

// Points are read through an accessor so clouds (SoA floats) and meshes (Vector3f) share code.
template <typename PointAt>
Similarity transform_for(std::size_t n, PointAt point_at, const NormalizeOptions& options,
                         const char* what) {
  if (!std::isfinite(options.target) || !(options.target > 0.f))
    throw InvalidInput(std::string("normalize: target size ") + std::to_string(options.target) +
                       ", expected > 0");
  if (n == 0) throw InvalidInput(std::string("normalize: the ") + what + " is empty");
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY);
  Eigen::Vector3d hi = Eigen::Vector3d::Constant(-INFINITY);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f p = point_at(i);
    if (!p.allFinite())
      throw InvalidInput(std::string("normalize: ") + what + " point " + std::to_string(i) +
                         " is not finite, expected finite coordinates");
    const Eigen::Vector3d q = p.cast<double>();
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
    sum += q;
  }
  const Eigen::Vector3d centre = options.centre == NormalizeCentre::kCentroid
                                     ? Eigen::Vector3d(sum / double(n))
                                     : 0.5 * (lo + hi);
  double size = 0.0;
  if (options.size == NormalizeSize::kHalfDiagonal) {
    size = 0.5 * (hi - lo).norm();
  } else {
    for (std::size_t i = 0; i < n; ++i)
      size = std::max(size, (point_at(i).template cast<double>() - centre).norm());
  }
  if (!(size > 0.0))
    throw InvalidInput(std::string("normalize: the ") + what +
                       " has size 0 (all points coincide), expected a positive extent");
  const double scale = options.target / size;
  Similarity s;
  s.scale = static_cast<float>(scale);
  s.translation = (-scale * centre).cast<float>();
  return s;
}

}  // namespace

Similarity invert(const Similarity& s) {
  check_similarity(s, "invert");
  Similarity inverse;
  inverse.scale = 1.f / s.scale;
  inverse.translation = -s.translation / s.scale;
  return inverse;
}

Similarity compose(const Similarity& first, const Similarity& second) {
  Similarity out;
  out.scale = second.scale * first.scale;
  out.translation = second.scale * first.translation + second.translation;
  return out;
}

void apply(const Similarity& s, SurfelCloud& cloud) {
  check_similarity(s, "apply");
  if (cloud.positions.size() != 3 * cloud.size())
    throw InvalidInput("apply: positions has " + std::to_string(cloud.positions.size()) +
                       " values, expected " + std::to_string(3 * cloud.size()));
  auto P = cloud.position_matrix();
  P = (s.scale * P).colwise() + s.translation;
  for (float& r : cloud.radii) r *= s.scale;
}

void apply(const Similarity& s, TriMesh& mesh) {
  check_similarity(s, "apply");
  for (Eigen::Vector3f& v : mesh.vertices) v = s.apply(v);
}

Similarity normalization_transform(const SurfelCloud& cloud, const NormalizeOptions& options) {
  if (cloud.positions.size() != 3 * cloud.size())
    throw InvalidInput("normalize: positions has " + std::to_string(cloud.positions.size()) +
                       " values, expected " + std::to_string(3 * cloud.size()));
  return transform_for(
      cloud.size(), [&](std::size_t i) { return cloud.position(i); }, options, "cloud");
}

Similarity normalization_transform(const TriMesh& mesh, const NormalizeOptions& options) {
  return transform_for(
      mesh.vertices.size(), [&](std::size_t i) { return mesh.vertices[i]; }, options, "mesh");
}

Similarity normalize(SurfelCloud& cloud, const NormalizeOptions& options) {
  const Similarity s = normalization_transform(cloud, options);
  apply(s, cloud);
  return s;
}

Similarity normalize(TriMesh& mesh, const NormalizeOptions& options) {
  const Similarity s = normalization_transform(mesh, options);
  apply(s, mesh);
  return s;
}

}  // namespace partgrasp
