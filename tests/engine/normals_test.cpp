#include "partgrasp/engine/normals.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "partgrasp/engine/builtin_shapes.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/mesh_to_surfels.hpp"
#include "partgrasp/engine/threads.hpp"

namespace partgrasp {
namespace {

const Eigen::Vector3f kSphereCentre(0.f, 0.f, 0.05f);  // builtin sphere, radius 0.05 m

double angle_deg(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  const double c = std::clamp<double>(a.normalized().dot(b.normalized()), -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

// Points on the true sphere (area samples of the builtin mesh pushed out radially, since its
// flat facets tilt by up to 8° from the sphere), with their normals scrambled, so only
// estimation can fix them.
SurfelCloud scrambled_sphere(std::size_t n) {
  SurfelCloud cloud = sample_surfels(make_builtin_shape("sphere"), n, 3);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f p = cloud.position(i);
    cloud.position_matrix().col(Eigen::Index(i)) =
        kSphereCentre + 0.05f * (p - kSphereCentre).normalized();
    cloud.normal_matrix().col(Eigen::Index(i)) = Eigen::Vector3f::UnitX();
  }
  return cloud;
}

void expect_radial(const SurfelCloud& cloud, double max_angle_deg, bool outward) {
  double worst = 0.0, sum = 0.0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f radial = cloud.position(i) - kSphereCentre;
    const Eigen::Vector3f n = cloud.normal(i);
    ASSERT_NEAR(n.norm(), 1.f, 1e-5f);
    const double angle = angle_deg(outward ? n : Eigen::Vector3f(-n), radial);
    worst = std::max(worst, angle);
    sum += angle;
  }
  EXPECT_LT(worst, max_angle_deg);
  EXPECT_LT(sum / double(cloud.size()), 1.0);  // typical errors are far below the worst
}

TEST(EstimateNormals, SampledSphereKnnNormalsAreRadialAndOutward) {
  SurfelCloud cloud = scrambled_sphere(5000);
  const NormalEstimationReport report = estimate_normals(cloud);  // k = 10, away from centroid
  EXPECT_EQ(report.fallback_count, 0u);
  expect_radial(cloud, 5.0, true);
  EXPECT_NO_THROW(validate(cloud));
}

TEST(EstimateNormals, RadiusSearchAlsoWorks) {
  SurfelCloud cloud = scrambled_sphere(5000);
  NormalEstimationOptions options;
  options.radius = 0.008f;
  EXPECT_EQ(estimate_normals(cloud, options).fallback_count, 0u);
  expect_radial(cloud, 5.0, true);
}

TEST(EstimateNormals, TowardViewpointAtTheCentrePointsInward) {
  SurfelCloud cloud = scrambled_sphere(5000);
  NormalEstimationOptions options;
  options.orientation = NormalOrientation::kTowardViewpoint;
  options.viewpoint = kSphereCentre;
  estimate_normals(cloud, options);
  expect_radial(cloud, 5.0, false);
}

TEST(EstimateNormals, TowardAFarViewpoint) {
  SurfelCloud cloud = scrambled_sphere(3000);
  NormalEstimationOptions options;
  options.orientation = NormalOrientation::kTowardViewpoint;
  options.viewpoint = {2.f, 0.f, 0.05f};
  estimate_normals(cloud, options);
  for (std::size_t i = 0; i < cloud.size(); ++i)
    EXPECT_GE(cloud.normal(i).dot(options.viewpoint - cloud.position(i)), 0.f) << "surfel " << i;
}

TEST(EstimateNormals, SameResultOnAnyThreadCount) {
  SurfelCloud one = scrambled_sphere(4000), two = one;
  set_thread_count(1);
  estimate_normals(one);
  set_thread_count(2);
  estimate_normals(two);
  set_thread_count(0);
  ASSERT_EQ(one.normals.size(), two.normals.size());
  EXPECT_EQ(std::memcmp(one.normals.data(), two.normals.data(), one.normals.size() * sizeof(float)),
            0);
}

TEST(EstimateNormals, IsolatedPointKeepsItsPreviousUnitNormal) {
  SurfelCloud cloud = scrambled_sphere(2000);
  cloud.push_back({0.f, 1.f, 0.05f}, Eigen::Vector3f(0.6f, 0.8f, 0.f), 0.01f);
  NormalEstimationOptions options;
  options.radius = 0.008f;  // the far point finds only itself
  const NormalEstimationReport report = estimate_normals(cloud, options);
  EXPECT_EQ(report.fallback_count, 1u);
  EXPECT_LT((cloud.normal(2000) - Eigen::Vector3f(0.6f, 0.8f, 0.f)).norm(), 1e-6f);
}

TEST(EstimateNormals, IsolatedPointWithoutNormalPointsAwayFromCentroid) {
  SurfelCloud cloud = scrambled_sphere(2000);
  cloud.push_back({0.f, 1.f, 0.05f}, Eigen::Vector3f::Zero(), 0.01f);
  cloud.normals.clear();  // no previous normals at all
  NormalEstimationOptions options;
  options.radius = 0.008f;
  EXPECT_EQ(estimate_normals(cloud, options).fallback_count, 1u);
  ASSERT_EQ(cloud.normals.size(), 3 * cloud.size());
  const Eigen::Vector3f expected = (cloud.position(2000) - centroid(cloud)).normalized();
  EXPECT_LT((cloud.normal(2000) - expected).norm(), 1e-5f);
  EXPECT_NO_THROW(validate(cloud));
}

TEST(EstimateNormals, TooFewPointsForKnnFallBack) {
  SurfelCloud cloud;
  cloud.push_back({0, 0, 0}, Eigen::Vector3f::UnitY(), 0.01f);
  cloud.push_back({1, 0, 0}, Eigen::Vector3f(3, 0, 0), 0.01f);  // not unit: not kept
  const NormalEstimationReport report = estimate_normals(cloud);
  EXPECT_EQ(report.fallback_count, 2u);
  // Point 0 keeps +y (oriented away from the centroid (0.5, 0, 0): y·(−0.5, 0, 0) = 0, kept).
  EXPECT_EQ(cloud.normal(0), Eigen::Vector3f::UnitY());
  EXPECT_LT((cloud.normal(1) - Eigen::Vector3f::UnitX()).norm(), 1e-6f);
}

TEST(EstimateNormals, RejectsBadOptionsAndPositions) {
  SurfelCloud cloud = scrambled_sphere(100);
  NormalEstimationOptions options;
  options.k = 2;
  EXPECT_THROW(estimate_normals(cloud, options), InvalidInput);
  options = {};
  options.radius = -0.1f;
  EXPECT_THROW(estimate_normals(cloud, options), InvalidInput);
  options.radius = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(estimate_normals(cloud, options), InvalidInput);

  cloud.positions[3 * 17 + 1] = std::numeric_limits<float>::quiet_NaN();
  try {
    estimate_normals(cloud);
    ADD_FAILURE() << "accepted a NaN position";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("surfel 17"), std::string::npos) << e.what();
  }
  cloud.positions.resize(10);
  EXPECT_THROW(estimate_normals(cloud), InvalidInput);
}

// --- reference_radii
// ------------------------------------------------------------------------------

// spec §1.2, written out directly: the 5 nearest (self included) by sorting all distances.
std::vector<double> brute_force_radii(const SurfelCloud& cloud) {
  const std::size_t n = cloud.size();
  std::vector<double> out(n);
  std::vector<std::size_t> order(n);
  for (std::size_t j = 0; j < n; ++j) {
    const Eigen::Vector3d p_j = cloud.position(j).cast<double>();
    const Eigen::Vector3d n_j = cloud.normal(j).cast<double>().normalized();
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return (cloud.position(a).cast<double>() - p_j).norm() <
             (cloud.position(b).cast<double>() - p_j).norm();
    });
    double longest = 0.0;
    for (std::size_t q = 0; q < std::min<std::size_t>(5, n); ++q) {
      const Eigen::Vector3d d = cloud.position(order[q]).cast<double>() - p_j;
      const double len = d.norm();
      if (len == 0.0) continue;
      if (std::fabs(n_j.dot(d / len)) < 0.5) longest = std::max(longest, len);
    }
    out[j] = std::max<double>(cloud.radii[j], 0.5 * longest);
  }
  return out;
}

SurfelCloud random_cloud(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);  // raw engine output: the same on every standard library
  auto unit = [&] { return static_cast<float>(rng() % 100001) / 100000.f; };
  SurfelCloud cloud;
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Vector3f normal(unit() - 0.5f, unit() - 0.5f, unit() - 0.5f);
    if (normal.norm() < 1e-3f) normal = Eigen::Vector3f::UnitZ();
    cloud.push_back(0.05f * Eigen::Vector3f(unit(), unit(), unit()), normal.normalized(),
                    0.0005f + 0.004f * unit());
  }
  return cloud;
}

TEST(ReferenceRadii, MatchesBruteForceWithBaseRadius) {
  SurfelCloud cloud = random_cloud(300, 8);
  SurfelCloud expected_input = cloud;
  // 3 mm is about half the typical neighbour distance here, so both sides of the max occur.
  std::fill(expected_input.radii.begin(), expected_input.radii.end(), 0.003f);
  const std::vector<double> expected = brute_force_radii(expected_input);
  reference_radii(cloud, 0.003f);
  std::size_t enlarged = 0, kept = 0;
  for (std::size_t j = 0; j < cloud.size(); ++j) {
    EXPECT_NEAR(cloud.radii[j], expected[j], 1e-7) << "surfel " << j;
    (expected[j] > 0.003f ? enlarged : kept) += 1;
  }
  EXPECT_GT(enlarged, 0u);  // both branches of the max are exercised
  EXPECT_GT(kept, 0u);
}

TEST(ReferenceRadii, OwnRadiiOverloadUsesEachSurfelsRadius) {
  SurfelCloud cloud = random_cloud(300, 9);
  const std::vector<double> expected = brute_force_radii(cloud);
  reference_radii(cloud);
  for (std::size_t j = 0; j < cloud.size(); ++j)
    EXPECT_NEAR(cloud.radii[j], expected[j], 1e-7) << "surfel " << j;
}

TEST(ReferenceRadii, PlanarGridInteriorGetsHalfTheSpacing) {
  constexpr int side = 10;
  constexpr float h = 0.004f;
  const std::vector<Eigen::Vector3f> normals = {Eigen::Vector3f::UnitZ(), Eigen::Vector3f::UnitX()};
  for (const Eigen::Vector3f& normal : normals) {
    SurfelCloud cloud;
    for (int y = 0; y < side; ++y)
      for (int x = 0; x < side; ++x) cloud.push_back({h * x, h * y, 0.f}, normal, 0.001f);
    reference_radii(cloud, 0.001f);
    for (int y = 1; y + 1 < side; ++y)
      for (int x = 1; x + 1 < side; ++x)
        EXPECT_NEAR(cloud.radii[y * side + x], 0.5f * h, 1e-7f) << x << ", " << y;
  }
}

TEST(ReferenceRadii, RejectsBadBaseRadiusAndInvalidCloud) {
  SurfelCloud cloud = random_cloud(20, 1);
  EXPECT_THROW(reference_radii(cloud, 0.f), InvalidInput);
  EXPECT_THROW(reference_radii(cloud, std::numeric_limits<float>::quiet_NaN()), InvalidInput);
  cloud.normals[0] = 5.f;  // not unit
  EXPECT_THROW(reference_radii(cloud, 0.001f), InvalidInput);
}

}  // namespace
}  // namespace partgrasp
