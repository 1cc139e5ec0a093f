#include "partgrasp/pipeline/perception/table_clusters.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <tuple>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <tbb/parallel_for.h>
#include <Eigen/Eigenvalues>

#include "partgrasp/engine/convex_hull.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/random.hpp"

namespace partgrasp {
namespace {

void check_table_options(const TableOptions& o) {
  if (!std::isfinite(o.distance_threshold) || o.distance_threshold <= 0.f)
    throw InvalidInput("TableOptions.distance_threshold: " + std::to_string(o.distance_threshold) +
                       " m, expected a finite value > 0");
  if (o.max_iterations < 1)
    throw InvalidInput("TableOptions.max_iterations: " + std::to_string(o.max_iterations) +
                       ", expected >= 1");
  if (!(o.probability > 0.0 && o.probability < 1.0))
    throw InvalidInput("TableOptions.probability: " + std::to_string(o.probability) +
                       ", expected a value in (0, 1)");
  if (o.expected_normal_W &&
      (!o.expected_normal_W->allFinite() || o.expected_normal_W->norm() < 1e-6f))
    throw InvalidInput("TableOptions.expected_normal_W: expected a finite, non-zero vector");
  if (!std::isfinite(o.max_angle_deg) || o.max_angle_deg < 0.f || o.max_angle_deg > 90.f)
    throw InvalidInput("TableOptions.max_angle_deg: " + std::to_string(o.max_angle_deg) +
                       ", expected a value in [0, 90]");
  if (o.score_sample < 0 || o.refine_iterations < 0 || o.min_inliers < 0)
    throw InvalidInput(
        "TableOptions: score_sample, refine_iterations and min_inliers must be >= 0");
}

// Orients n toward the expected normal (or +z) and checks the angle. False: not acceptable.
bool orient_and_accept(Eigen::Vector3d& n, double& d, const TableOptions& o, double cos_max) {
  const Eigen::Vector3d e = o.expected_normal_W ? o.expected_normal_W->cast<double>().normalized()
                                                : Eigen::Vector3d::UnitZ();
  if (n.dot(e) < 0.0) {
    n = -n;
    d = -d;
  }
  return !o.expected_normal_W || n.dot(e) >= cos_max;
}

std::vector<std::int32_t> inliers_of(const SurfelCloud& scene, const Eigen::Vector3d& n, double d,
                                     double threshold) {
  std::vector<std::int32_t> out;
  const std::size_t count = scene.size();
  const float* p = scene.positions.data();
  for (std::size_t i = 0; i < count; ++i) {
    const double s = n.x() * p[3 * i] + n.y() * p[3 * i + 1] + n.z() * p[3 * i + 2] + d;
    if (std::abs(s) <= threshold) out.push_back(std::int32_t(i));
  }
  return out;
}

// Least-squares plane (total least squares: the normal is the smallest principal axis) of the
// given surfels, accumulated in double in index order.
bool fit_plane(const SurfelCloud& scene, const std::vector<std::int32_t>& idx, Eigen::Vector3d& n,
               double& d) {
  if (idx.size() < 3) return false;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (std::int32_t i : idx) mean += scene.position(std::size_t(i)).cast<double>();
  mean /= double(idx.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::int32_t i : idx) {
    const Eigen::Vector3d q = scene.position(std::size_t(i)).cast<double>() - mean;
    cov += q * q.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  if (eig.info() != Eigen::Success) return false;
  n = eig.eigenvectors().col(0).normalized();  // eigenvalues ascending
  d = -n.dot(mean);
  return n.allFinite();
}

}  // namespace

TableFit find_table(const SurfelCloud& scene, const TableOptions& o) {
  check_table_options(o);
  validate(scene, "scene");
  const std::size_t n = scene.size();
  if (n < 3)
    throw NoSolution("find_table: the scene has " + std::to_string(n) +
                     " surfels, expected at least 3");

  // The surfels hypotheses are scored on: a fixed random subset (partial Fisher-Yates).
  std::vector<std::int32_t> sample(n);
  std::iota(sample.begin(), sample.end(), 0);
  if (o.score_sample > 0 && n > std::size_t(o.score_sample)) {
    SplitMix64 rng(o.seed, ~std::uint64_t{0});
    for (std::size_t i = 0; i < std::size_t(o.score_sample); ++i) {
      const std::size_t j = i + rng.below(std::uint32_t(n - i));
      std::swap(sample[i], sample[j]);
    }
    sample.resize(std::size_t(o.score_sample));
    std::sort(sample.begin(), sample.end());
  }
  const std::size_t m = sample.size();
  std::vector<float> xyz(3 * m);
  for (std::size_t i = 0; i < m; ++i)
    for (int a = 0; a < 3; ++a) xyz[3 * i + a] = scene.positions[3 * std::size_t(sample[i]) + a];

  const double cos_max = std::cos(double(o.max_angle_deg) * M_PI / 180.0);
  const double thr = o.distance_threshold;

  struct Hypothesis {
    long long inliers = -1;  // -1: degenerate or rejected by the normal test
    Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
    double d = 0.0;
  };
  Hypothesis best;
  int best_iteration = -1;
  int iterations = 0;
  double needed = double(o.max_iterations);
  // Batches of fixed size, evaluated in parallel; the stopping test runs between batches, so
  // the number of hypotheses (and the winner) does not depend on the thread count.
  constexpr int kBatch = 64;
  while (iterations < o.max_iterations && double(iterations) < needed) {
    const int count = std::min(kBatch, o.max_iterations - iterations);
    std::vector<Hypothesis> batch(static_cast<std::size_t>(count));
    tbb::parallel_for(0, count, [&](int b) {
      const int it = iterations + b;
      SplitMix64 rng(o.seed, std::uint64_t(it));
      std::uint32_t i0 = rng.below(std::uint32_t(m)), i1 = rng.below(std::uint32_t(m)),
                    i2 = rng.below(std::uint32_t(m));
      if (i0 == i1 || i0 == i2 || i1 == i2) return;
      auto point = [&](std::uint32_t i) {
        return Eigen::Vector3d(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
      };
      const Eigen::Vector3d a = point(i0), pb = point(i1), pc = point(i2);
      Eigen::Vector3d normal = (pb - a).cross(pc - a);
      const double len = normal.norm();
      if (!(len > 1e-12)) return;
      normal /= len;
      double d = -normal.dot(a);
      if (!orient_and_accept(normal, d, o, cos_max)) return;
      long long inl = 0;
      const float nx = float(normal.x()), ny = float(normal.y()), nz = float(normal.z());
      const float df = float(d), tf = float(thr);
      for (std::size_t i = 0; i < m; ++i) {
        const float s = nx * xyz[3 * i] + ny * xyz[3 * i + 1] + nz * xyz[3 * i + 2] + df;
        inl += std::abs(s) <= tf;
      }
      batch[std::size_t(b)] = {inl, normal, d};
    });
    for (int b = 0; b < count; ++b) {
      if (batch[std::size_t(b)].inliers > best.inliers) {
        best = batch[std::size_t(b)];
        best_iteration = iterations + b;
      }
    }
    iterations += count;
    if (best.inliers > 0) {
      const double w = double(best.inliers) / double(m);
      const double all_in = w * w * w;
      if (all_in >= 1.0)
        needed = 0.0;
      else
        needed = std::log(1.0 - o.probability) / std::log(1.0 - all_in);
    }
  }
  if (best_iteration < 0)
    throw NoSolution("find_table: no plane within " + std::to_string(o.max_angle_deg) +
                     " degrees of the expected normal found in " + std::to_string(iterations) +
                     " RANSAC iterations");

  TableFit fit;
  fit.iterations = iterations;
  Eigen::Vector3d normal = best.n;
  double d = best.d;
  fit.inliers = inliers_of(scene, normal, d, thr);
  // Least-squares refits on the support of the plane: inliers whose surfel normal faces the
  // same way as the plane (within max_angle_deg) and lying within a band of three robust
  // standard deviations. Without this the feet of objects (their walls and floors in the lowest
  // th_plane) drag and tilt the fit.
  double band = thr;
  for (int r = 0; r < o.refine_iterations; ++r) {
    std::vector<std::int32_t> support;
    std::vector<double> dist;
    for (std::int32_t i : fit.inliers) {
      const Eigen::Vector3d p = scene.position(std::size_t(i)).cast<double>();
      const double s = normal.dot(p) + d;
      if (std::abs(s) <= band &&
          scene.normal(std::size_t(i)).cast<double>().dot(normal) >= cos_max) {
        support.push_back(i);
        dist.push_back(std::abs(s));
      }
    }
    Eigen::Vector3d n2;
    double d2 = 0.0;
    if (support.size() < 3 || !fit_plane(scene, support, n2, d2) ||
        !orient_and_accept(n2, d2, o, cos_max))
      break;
    normal = n2;
    d = d2;
    std::nth_element(dist.begin(), dist.begin() + std::ptrdiff_t(dist.size() / 2), dist.end());
    const double sigma = 1.4826 * dist[dist.size() / 2];
    band = std::clamp(3.0 * sigma, 0.1 * thr, thr);
  }
  fit.inliers = inliers_of(scene, normal, d, thr);
  if (fit.inliers.size() < std::max<std::size_t>(3, std::size_t(o.min_inliers)))
    throw NoSolution("find_table: the best plane has " + std::to_string(fit.inliers.size()) +
                     " inliers, expected at least " + std::to_string(o.min_inliers));
  fit.plane.normal_W = normal.cast<float>();
  fit.plane.offset = float(d);
  return fit;
}

ObjectClusters extract_objects(const SurfelCloud& scene, const ObjectOptions& o) {
  if (!std::isfinite(o.cluster_tolerance) || o.cluster_tolerance <= 0.f)
    throw InvalidInput("ObjectOptions.cluster_tolerance: " + std::to_string(o.cluster_tolerance) +
                       " m, expected a finite value > 0");
  if (!std::isfinite(o.voxel_leaf) || o.voxel_leaf < 0.f)
    throw InvalidInput("ObjectOptions.voxel_leaf: " + std::to_string(o.voxel_leaf) +
                       " m, expected a finite value >= 0");
  if (!std::isfinite(o.min_height) || !std::isfinite(o.max_height) ||
      !std::isfinite(o.extent_margin) || !std::isfinite(o.min_height_floor))
    throw InvalidInput(
        "ObjectOptions: min_height, min_height_floor, max_height and extent_margin must be "
        "finite");
  if (o.min_cluster_points < 0 || o.max_cluster_points < o.min_cluster_points)
    throw InvalidInput("ObjectOptions: expected 0 <= min_cluster_points <= max_cluster_points");

  ObjectClusters out;
  out.table = find_table(scene, o.table);

  const TablePlane& plane = out.table.plane;
  const Eigen::Vector3d n = plane.normal_W.cast<double>();
  const double d = plane.offset;
  const double max_h = o.max_height;

  // The table's extent: the convex hull of its inliers in plane coordinates (u, v).
  const Eigen::Vector3d u =
      (std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY())
          .cross(n)
          .normalized();
  const Eigen::Vector3d v = n.cross(u);
  // Inliers facing up only, for the table's extent and thickness: the feet of objects beside the
  // table are inliers too, and would stretch the hull out to them; the lower sides of objects
  // on it are inliers too, and would thicken it.
  std::vector<Eigen::Vector2d> uv;
  std::vector<double> deviation;
  uv.reserve(out.table.inliers.size());
  deviation.reserve(out.table.inliers.size());
  const double cos_max = std::cos(double(o.table.max_angle_deg) * M_PI / 180.0);
  for (std::int32_t i : out.table.inliers) {
    if (scene.normal(std::size_t(i)).cast<double>().dot(n) < cos_max) continue;
    const Eigen::Vector3d p = scene.position(std::size_t(i)).cast<double>();
    uv.emplace_back(u.dot(p), v.dot(p));
    deviation.push_back(std::abs(n.dot(p) + d));
  }
  // σ̂ = 1.4826 · MAD (the plane is the inliers' least-squares fit, so their median distance is
  // close to 0 and |distance| is the absolute deviation).
  double sigma = 0.0;
  if (!deviation.empty()) {
    const auto mid = deviation.begin() + std::ptrdiff_t(deviation.size() / 2);
    std::nth_element(deviation.begin(), mid, deviation.end());
    sigma = 1.4826 * *mid;
  }
  out.table_sigma = float(sigma);
  const double threshold = o.table.distance_threshold;
  const double min_h =
      o.min_height >= 0.f
          ? double(o.min_height)
          : std::clamp(4.0 * sigma, std::min(double(o.min_height_floor), threshold), threshold);
  out.min_height = float(min_h);
  std::vector<Eigen::Vector2d> hull;
  if (o.within_table_extent) hull = convex_hull_2d(std::move(uv));
  auto inside_extent = [&](const Eigen::Vector3d& p) {
    if (!o.within_table_extent) return true;
    if (hull.size() < 3) return false;
    const Eigen::Vector2d q(u.dot(p), v.dot(p));
    for (std::size_t k = 0; k < hull.size(); ++k) {
      const Eigen::Vector2d& a = hull[k];
      const Eigen::Vector2d& b = hull[(k + 1) % hull.size()];
      const Eigen::Vector2d e = b - a;
      // Distance of q to the left of edge a->b (inside for a counter-clockwise hull).
      const double left = (e.x() * (q.y() - a.y()) - e.y() * (q.x() - a.x())) / e.norm();
      if (left < -double(o.extent_margin)) return false;
    }
    return true;
  };

  std::vector<std::int32_t> kept;
  for (std::size_t i = 0; i < scene.size(); ++i) {
    const Eigen::Vector3d p = scene.position(i).cast<double>();
    const double h = n.dot(p) + d;
    if (h > min_h && h <= max_h && inside_extent(p)) kept.push_back(std::int32_t(i));
  }

  // Voxels: the kept surfels sorted by voxel key; each voxel is its surfels' centroid.
  std::vector<std::int32_t> voxel_of(kept.size());
  pcl::PointCloud<pcl::PointXYZ>::Ptr centres(new pcl::PointCloud<pcl::PointXYZ>);
  {
    using Key = std::array<std::int64_t, 3>;
    std::vector<std::pair<Key, std::int32_t>> keyed(kept.size());  // (key, position in kept)
    for (std::size_t k = 0; k < kept.size(); ++k) {
      const Eigen::Vector3f p = scene.position(std::size_t(kept[k]));
      Key key{std::int64_t(k), 0, 0};
      if (o.voxel_leaf > 0.f)
        for (int a = 0; a < 3; ++a)
          key[std::size_t(a)] = std::int64_t(std::floor(double(p[a]) / double(o.voxel_leaf)));
      keyed[k] = {key, std::int32_t(k)};
    }
    std::sort(keyed.begin(), keyed.end());
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    std::size_t members = 0;
    for (std::size_t k = 0; k < keyed.size(); ++k) {
      if (k > 0 && keyed[k].first != keyed[k - 1].first) {
        const Eigen::Vector3d c = sum / double(members);
        centres->push_back(pcl::PointXYZ(float(c.x()), float(c.y()), float(c.z())));
        sum.setZero();
        members = 0;
      }
      sum += scene.position(std::size_t(kept[std::size_t(keyed[k].second)])).cast<double>();
      ++members;
      voxel_of[std::size_t(keyed[k].second)] = std::int32_t(centres->size());
    }
    if (members > 0) {
      const Eigen::Vector3d c = sum / double(members);
      centres->push_back(pcl::PointXYZ(float(c.x()), float(c.y()), float(c.z())));
    }
  }

  std::vector<std::int32_t> cluster_of_voxel(centres->size(), -1);
  int n_clusters = 0;
  if (!centres->empty()) {
    pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
    tree->setInputCloud(centres);
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> ece;
    ece.setClusterTolerance(double(o.cluster_tolerance));
    ece.setMinClusterSize(1);  // the size limits apply to surfels, below
    ece.setMaxClusterSize(std::numeric_limits<int>::max());
    ece.setSearchMethod(tree);
    ece.setInputCloud(centres);
    std::vector<pcl::PointIndices> found;
    ece.extract(found);
    for (const pcl::PointIndices& c : found) {
      for (int i : c.indices) cluster_of_voxel[std::size_t(i)] = n_clusters;
      ++n_clusters;
    }
  }

  std::vector<std::vector<std::int32_t>> members(static_cast<std::size_t>(n_clusters));
  for (std::size_t k = 0; k < kept.size(); ++k) {
    const std::int32_t c = cluster_of_voxel[std::size_t(voxel_of[k])];
    if (c >= 0) members[std::size_t(c)].push_back(kept[k]);  // kept is ascending
  }
  struct Candidate {
    std::vector<std::int32_t> idx;
    Eigen::Vector3d centroid;
  };
  std::vector<Candidate> candidates;
  for (auto& idx : members) {
    if (idx.size() < std::size_t(o.min_cluster_points) ||
        idx.size() > std::size_t(o.max_cluster_points))
      continue;
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (std::int32_t i : idx) c += scene.position(std::size_t(i)).cast<double>();
    c /= double(idx.size());
    candidates.push_back({std::move(idx), c});
  }
  // A total order that depends only on the clusters' content.
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
    if (a.idx.size() != b.idx.size()) return a.idx.size() > b.idx.size();
    return std::tie(a.centroid.x(), a.centroid.y(), a.centroid.z(), a.idx.front()) <
           std::tie(b.centroid.x(), b.centroid.y(), b.centroid.z(), b.idx.front());
  });
  std::vector<std::uint8_t> keep(scene.size(), 0);
  for (Candidate& c : candidates) {
    for (std::int32_t i : c.idx) keep[std::size_t(i)] = 1;
    out.clusters.push_back(select_surfels(scene, keep));
    for (std::int32_t i : c.idx) keep[std::size_t(i)] = 0;
    out.indices.push_back(std::move(c.idx));
  }
  return out;
}

}  // namespace partgrasp
