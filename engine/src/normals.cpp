#include "partgrasp/engine/normals.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <pcl/features/normal_3d_omp.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/search/kdtree.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/pcl_convert.hpp"
#include "partgrasp/engine/threads.hpp"

namespace partgrasp {
namespace {

// The reference renderer's neighbourhood: 5 nearest, the point itself among them (spec §1.2).
constexpr int kRadiusNeighbours = 5;
// |n̂·d̂| below this puts a neighbour near the tangent plane (spec §1.2).
constexpr float kTangentCos = 0.5f;

void check_positions(const SurfelCloud& cloud, const char* fn) {
  const std::size_t n = cloud.size();
  if (cloud.positions.size() != 3 * n)
    throw InvalidInput(std::string(fn) + ": positions has " +
                       std::to_string(cloud.positions.size()) + " values, expected " +
                       std::to_string(3 * n) + " (" + std::to_string(n) + " surfels)");
  for (std::size_t i = 0; i < n; ++i)
    if (!cloud.position(i).allFinite())
      throw InvalidInput(std::string(fn) + ": surfel " + std::to_string(i) +
                         ": position is not finite, expected finite coordinates");
}

bool is_unit(const Eigen::Vector3f& n) {
  return n.allFinite() && std::fabs(n.norm() - 1.f) <= 1e-3f;
}

}  // namespace

NormalEstimationReport estimate_normals(SurfelCloud& cloud,
                                        const NormalEstimationOptions& options) {
  if (!std::isfinite(options.radius) || options.radius < 0.f)
    throw InvalidInput("estimate_normals: radius " + std::to_string(options.radius) +
                       " m, expected 0 (use k) or > 0");
  if (options.radius == 0.f && options.k < 3)
    throw InvalidInput("estimate_normals: k " + std::to_string(options.k) +
                       ", expected at least 3 neighbours for a plane");
  if (options.orientation == NormalOrientation::kTowardViewpoint && !options.viewpoint.allFinite())
    throw InvalidInput("estimate_normals: the viewpoint is not finite");
  check_positions(cloud, "estimate_normals");
  const std::size_t n = cloud.size();
  NormalEstimationReport report;
  if (n == 0) return report;
  if (cloud.normals.size() != 3 * n) cloud.normals.assign(3 * n, 0.f);  // no previous normals

  auto points = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>(to_pcl_xyz(cloud));
#if defined(__SANITIZE_THREAD__)
  // libgomp (PCL's OpenMP runtime) is not instrumented, so ThreadSanitizer cannot follow an
  // OpenMP region and reports its pool threads as racing with the next call: one thread there.
  // The normals do not depend on the thread count.
  const int omp_threads = 1;
#else
  const int omp_threads = thread_count();
#endif
  pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> estimator(omp_threads);
  estimator.setInputCloud(points);
  estimator.setSearchMethod(pcl::make_shared<pcl::search::KdTree<pcl::PointXYZ>>());
  if (options.radius > 0.f)
    estimator.setRadiusSearch(options.radius);
  else
    estimator.setKSearch(options.k);
  // PCL flips toward its viewpoint (the origin unless set); we orient again below anyway.
  const Eigen::Vector3f& vp = options.viewpoint;
  estimator.setViewPoint(vp.x(), vp.y(), vp.z());
  pcl::PointCloud<pcl::Normal> estimated;
  estimator.compute(estimated);
  if (estimated.size() != n)
    throw Error("estimate_normals: PCL returned " + std::to_string(estimated.size()) +
                " normals for " + std::to_string(n) + " points");

  const Eigen::Vector3f c = centroid(cloud);
  auto N = cloud.normal_matrix();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f p = cloud.position(i);
    const Eigen::Vector3f outward = p - c;
    Eigen::Vector3f normal = estimated[i].getNormalVector3fMap();
    if (!normal.allFinite() || !(normal.norm() > 0.f)) {
      ++report.fallback_count;
      const Eigen::Vector3f previous = N.col(Eigen::Index(i));
      if (is_unit(previous))
        normal = previous;
      else if (outward.norm() > 0.f)
        normal = outward;
      else
        normal = Eigen::Vector3f::UnitZ();
    }
    normal.normalize();
    const Eigen::Vector3f toward = options.orientation == NormalOrientation::kTowardViewpoint
                                       ? Eigen::Vector3f(vp - p)
                                       : outward;
    if (normal.dot(toward) < 0.f) normal = -normal;
    N.col(Eigen::Index(i)) = normal;
  }
  return report;
}

void reference_radii(SurfelCloud& cloud, float base_radius) {
  if (!std::isfinite(base_radius) || !(base_radius > 0.f))
    throw InvalidInput("reference_radii: base radius " + std::to_string(base_radius) +
                       " m, expected > 0");
  std::fill(cloud.radii.begin(), cloud.radii.end(), base_radius);
  reference_radii(cloud);
}

void reference_radii(SurfelCloud& cloud) {
  validate(cloud, "reference_radii");
  const std::size_t n = cloud.size();
  if (n == 0) return;

  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>(to_pcl_xyz(cloud)));
  std::vector<float> enlarged(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      pcl::Indices neighbours;
                      std::vector<float> sq_distances;
                      for (std::size_t j = range.begin(); j != range.end(); ++j) {
                        const Eigen::Vector3f p_j = cloud.position(j);
                        const Eigen::Vector3f n_j = cloud.normal(j).normalized();
                        tree.nearestKSearch(static_cast<pcl::index_t>(j), kRadiusNeighbours,
                                            neighbours, sq_distances);
                        float longest = 0.f;
                        for (const pcl::index_t k : neighbours) {
                          const Eigen::Vector3f d = cloud.position(std::size_t(k)) - p_j;
                          const float length = d.norm();
                          if (!(length > 0.f)) continue;  // the point itself, or a duplicate: 0/0
                          if (std::fabs(n_j.dot(d)) < kTangentCos * length)
                            longest = std::max(longest, length);
                        }
                        enlarged[j] = std::max(cloud.radii[j], 0.5f * longest);
                      }
                    });
  cloud.radii = std::move(enlarged);
}

}  // namespace partgrasp
