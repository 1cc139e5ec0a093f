#include <cmath>
#include <set>
#include <tuple>

#include <gtest/gtest.h>

#include "partgrasp/engine/camera.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/view_set.hpp"

namespace partgrasp {
namespace {

SurfelCloud two_point_cloud(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  SurfelCloud c;
  c.push_back(a, Eigen::Vector3f::UnitZ(), 0.01f);
  c.push_back(b, Eigen::Vector3f::UnitZ(), 0.01f);
  return c;
}

void expect_rotation(const Eigen::Matrix3f& R) {
  EXPECT_LT((R.transpose() * R - Eigen::Matrix3f::Identity()).norm(), 1e-5f);
  EXPECT_NEAR(R.determinant(), 1.f, 1e-5f);
}

TEST(Camera, ProjectsThroughPrincipalPointAndFollowsOpenCvAxes) {
  const Intrinsics K = Intrinsics::square(256);
  EXPECT_EQ(K.cx, 128.f);
  const Camera cam = look_at(K, {0, 0, 2}, {0, 0, 0}, Eigen::Vector3f::UnitY());
  const Eigen::Vector3f centre = cam.project({0, 0, 0});
  EXPECT_NEAR(centre.x(), 128.f, 1e-4f);
  EXPECT_NEAR(centre.y(), 128.f, 1e-4f);
  EXPECT_NEAR(centre.z(), 2.f, 1e-5f);
  // World +y is "up" in this image, so it maps to smaller v (rows grow downward).
  EXPECT_LT(cam.project({0, 0.1f, 0}).y(), 128.f);
  // u = f x / z + c: 0.5 m at 2 m with f = 256 is 64 px.
  EXPECT_NEAR(std::fabs(cam.project({0.5f, 0, 0}).x() - 128.f), 64.f, 1e-3f);
  expect_rotation(cam.X_WC.linear());
}

TEST(Camera, LookAtRejectsDegenerateInput) {
  const Intrinsics K = Intrinsics::square(64);
  EXPECT_THROW(look_at(K, {1, 1, 1}, {1, 1, 1}), InvalidInput);
  EXPECT_THROW(look_at(K, {0, 0, 1}, {0, 0, 0}, Eigen::Vector3f::UnitZ()), InvalidInput);
}

TEST(ViewSet, FramingFollowsPaperAndReferenceFormulas) {
  const SurfelCloud c = two_point_cloud({-1, 0, 0}, {3, 2, 0});
  const Intrinsics K = Intrinsics::square(256);
  const ViewFraming paper = frame_cloud(c, K, CentreMode::paper);
  EXPECT_TRUE(paper.centre_W.isApprox(Eigen::Vector3f(1, 1, 0)));
  // rho_max = |(2, 1, 0)| = sqrt 5; rho_proj = 2.4 rho_max with f = w.
  EXPECT_NEAR(paper.distance, 2.4f * std::sqrt(5.f), 1e-4f);
  const ViewFraming ref = frame_cloud(c, K, CentreMode::ref);
  EXPECT_TRUE(ref.centre_W.isApprox(Eigen::Vector3f(1, 1, 0)));
  EXPECT_NEAR(ref.distance, 1.1f * std::sqrt(5.f) / 0.45f, 1e-4f);
  EXPECT_THROW(frame_cloud(SurfelCloud{}, K, CentreMode::paper), InvalidInput);
}

TEST(ViewSet, ReferenceGridHas40ViewsAnd26Centres) {
  const Intrinsics K = Intrinsics::square(256);
  const ViewFraming f{{0.5f, -0.25f, 1.f}, 3.f};
  const auto views = reference_grid_views(K, f);
  ASSERT_EQ(views.size(), 40u);
  std::set<std::tuple<long, long, long>> centres;
  for (std::size_t k = 0; k < views.size(); ++k) {
    const Camera& cam = views[k];
    expect_rotation(cam.X_WC.linear());
    const Eigen::Vector3f C = cam.centre_W();
    EXPECT_NEAR((C - f.centre_W).norm(), 3.f, 1e-4f);
    // The principal axis points from the camera to the centre.
    EXPECT_GT(cam.axis_W().dot((f.centre_W - C).normalized()), 1.f - 1e-5f);
    // theta_z is innermost: y axis = (-sin tz, cos tz, 0), spec §1.4.
    const float tz = float(k % 8) * 45.f * float(M_PI) / 180.f;
    EXPECT_TRUE(
        cam.X_WC.linear().col(1).isApprox(Eigen::Vector3f(-std::sin(tz), std::cos(tz), 0), 1e-5f));
    centres.insert({std::lround(C.x() * 1e4), std::lround(C.y() * 1e4), std::lround(C.z() * 1e4)});
  }
  EXPECT_EQ(centres.size(), 26u);
  // View 0 (theta_y = 0): camera below the centre, looking up +z.
  EXPECT_TRUE(views[0].centre_W().isApprox(f.centre_W + Eigen::Vector3f(0, 0, -3), 1e-5f));
}

TEST(ViewSet, SphereViewsAreUniformAndUpright) {
  const Intrinsics K = Intrinsics::square(128);
  const ViewFraming f{{0, 0, 0}, 2.f};
  const auto views = sphere_views(K, f, 100);
  ASSERT_EQ(views.size(), 100u);
  Eigen::Vector3f mean = Eigen::Vector3f::Zero();
  double min_sep = 10;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const Camera& cam = views[i];
    expect_rotation(cam.X_WC.linear());
    EXPECT_NEAR(cam.centre_W().norm(), 2.f, 1e-4f);
    EXPECT_GT(cam.axis_W().dot(-cam.centre_W().normalized()), 1.f - 1e-5f);
    // World +z shows up in the image: a point above the centre projects above the middle row.
    if (std::fabs(cam.axis_W().z()) < 0.99f) {
      EXPECT_LT(cam.project({0, 0, 0.1f}).y(), 64.f);
    }
    mean += cam.centre_W();
    for (std::size_t j = 0; j < i; ++j)
      min_sep = std::min<double>(min_sep, (cam.centre_W() - views[j].centre_W()).norm());
  }
  EXPECT_LT(mean.norm() / 100.f, 0.05f);  // balanced around the sphere
  EXPECT_GT(min_sep, 0.2);                // Fibonacci points on r = 2: spacing ~ 2 sqrt(4 pi / N)
}

TEST(ViewSet, MakeViewsParsesNamesAndRejectsOthers) {
  const Intrinsics K = Intrinsics::square(64);
  const ViewFraming f{{0, 0, 0}, 1.f};
  EXPECT_EQ(make_views("grid", K, f).size(), 40u);
  EXPECT_EQ(make_views("grid:90,45", K, f).size(), 3u * 8u);
  EXPECT_EQ(make_views("grid:45,30", K, f).size(), 5u * 12u);
  EXPECT_EQ(make_views("sphere:7", K, f).size(), 7u);
  for (const char* bad : {"", "sphere", "sphere:x", "sphere:0", "grid:45", "grid:0,45", "cube:3"}) {
    try {
      make_views(bad, K, f);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find("expected"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace partgrasp
