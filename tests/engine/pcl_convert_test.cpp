#include "partgrasp/engine/pcl_convert.hpp"

#include <cstring>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "partgrasp/engine/error.hpp"

namespace partgrasp {
namespace {

SurfelCloud random_cloud(std::size_t n, bool labelled, bool coloured) {
  std::mt19937 rng(3);  // raw engine output only: identical on every standard library
  auto unit = [&] { return static_cast<float>(rng() % 20001) / 10000.f - 1.f; };
  SurfelCloud cloud;
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Vector3f normal(unit(), unit(), unit() + 3.f);
    cloud.push_back({unit(), unit(), unit()}, normal.normalized(), 0.001f + 0.01f * (unit() + 1));
  }
  if (labelled) {
    cloud.label_set.add("body");
    cloud.label_set.add("handle");
    for (std::size_t i = 0; i < n; ++i)
      cloud.labels.push_back(static_cast<std::int32_t>(i % 3) - 1);
  }
  if (coloured)
    for (std::size_t i = 0; i < 3 * n; ++i)
      cloud.colors.push_back(static_cast<std::uint8_t>(rng()));
  return cloud;
}

template <typename T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

TEST(PclConvert, SurfelFieldsMatchThePlanes) {
  const SurfelCloud cloud = random_cloud(40, false, true);
  const auto points = to_pcl_surfels(cloud);
  ASSERT_EQ(points.size(), cloud.size());
  EXPECT_EQ(points.width, 40u);
  EXPECT_EQ(points.height, 1u);
  EXPECT_TRUE(points.is_dense);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const pcl::PointSurfel& p = points[i];
    EXPECT_EQ(p.getVector3fMap(), cloud.position(i));
    EXPECT_EQ(p.getNormalVector3fMap(), cloud.normal(i));
    EXPECT_EQ(p.radius, cloud.radii[i]);
    EXPECT_EQ(p.r, cloud.colors[3 * i]);
    EXPECT_EQ(p.g, cloud.colors[3 * i + 1]);
    EXPECT_EQ(p.b, cloud.colors[3 * i + 2]);
    EXPECT_EQ(p.a, 255);
  }
}

TEST(PclConvert, RoundTripKeepsEveryPlaneWithLabelsBeside) {
  const SurfelCloud cloud = random_cloud(100, true, true);
  const SurfelCloud back = from_pcl_surfels(to_pcl_surfels(cloud), cloud.labels, cloud.label_set);
  EXPECT_TRUE(same_bytes(back.positions, cloud.positions));
  EXPECT_TRUE(same_bytes(back.normals, cloud.normals));
  EXPECT_TRUE(same_bytes(back.radii, cloud.radii));
  EXPECT_EQ(back.labels, cloud.labels);
  EXPECT_EQ(back.colors, cloud.colors);
  ASSERT_EQ(back.label_set.size(), 2);
  EXPECT_EQ(back.label_set.entries[1].name, "handle");
  EXPECT_NO_THROW(validate(back));
}

TEST(PclConvert, CloudWithoutColoursComesBackWithoutColours) {
  const SurfelCloud cloud = random_cloud(20, false, false);
  const auto points = to_pcl_surfels(cloud);
  for (const auto& p : points) EXPECT_EQ(p.rgba, 0u);
  const SurfelCloud back = from_pcl_surfels(points);
  EXPECT_FALSE(back.has_colors());
  EXPECT_FALSE(back.has_labels());
  EXPECT_TRUE(same_bytes(back.positions, cloud.positions));
}

TEST(PclConvert, AnyAlphaMeansColoured) {
  pcl::PointCloud<pcl::PointSurfel> points;
  points.resize(3);  // PCL's default points: rgba 0
  points[1].r = 10;
  points[1].g = 20;
  points[1].b = 30;
  points[1].a = 255;
  const SurfelCloud cloud = from_pcl_surfels(points);
  ASSERT_TRUE(cloud.has_colors());
  EXPECT_EQ(cloud.colors, (std::vector<std::uint8_t>{0, 0, 0, 10, 20, 30, 0, 0, 0}));
}

TEST(PclConvert, RejectsLabelsOfWrongCount) {
  const auto points = to_pcl_surfels(random_cloud(5, false, false));
  const std::vector<std::int32_t> labels(4, 0);
  try {
    from_pcl_surfels(points, labels);
    ADD_FAILURE() << "accepted 4 labels for 5 points";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("4 labels"), std::string::npos) << e.what();
  }
}

TEST(PclConvert, RejectsIncompletePlanes) {
  SurfelCloud cloud = random_cloud(5, false, false);
  cloud.normals.resize(6);
  EXPECT_THROW(to_pcl_surfels(cloud), InvalidInput);
  EXPECT_THROW(to_pcl_point_normals(cloud), InvalidInput);
  EXPECT_NO_THROW(to_pcl_xyz(cloud));
  cloud.positions.pop_back();
  EXPECT_THROW(to_pcl_xyz(cloud), InvalidInput);
}

TEST(PclConvert, XyzAndPointNormalHelpers) {
  const SurfelCloud cloud = random_cloud(30, false, false);
  const auto xyz = to_pcl_xyz(cloud);
  const auto pn = to_pcl_point_normals(cloud);
  ASSERT_EQ(xyz.size(), cloud.size());
  ASSERT_EQ(pn.size(), cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    EXPECT_EQ(xyz[i].getVector3fMap(), cloud.position(i));
    EXPECT_EQ(pn[i].getVector3fMap(), cloud.position(i));
    EXPECT_EQ(pn[i].getNormalVector3fMap(), cloud.normal(i));
  }
}

TEST(PclConvert, EmptyCloud) {
  const SurfelCloud empty;
  EXPECT_EQ(to_pcl_surfels(empty).size(), 0u);
  EXPECT_TRUE(from_pcl_surfels(pcl::PointCloud<pcl::PointSurfel>()).empty());
}

}  // namespace
}  // namespace partgrasp
