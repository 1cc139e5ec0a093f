// Convex pieces: signed distances against their definitions (and a hull of a box against the
// box), bounds that hold the piece, rigid moves, and bad shapes refused.
#include "partgrasp/engine/convex_piece.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/random.hpp"

namespace partgrasp {
namespace {

using Vec3 = Eigen::Vector3d;

Eigen::Isometry3d pose(const Vec3& axis_angle, const Vec3& p) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  if (axis_angle.norm() > 0)
    X.linear() = Eigen::AngleAxisd(axis_angle.norm(), axis_angle.normalized()).toRotationMatrix();
  X.translation() = p;
  return X;
}

TEST(ConvexPiece, BoxDistanceIsTheBoxDefinition) {
  const Eigen::Isometry3d X = pose({0.3, -0.2, 0.9}, {0.1, 0.2, -0.05});
  const ConvexPiece box = box_piece(X, {0.03, 0.02, 0.01}, 4);
  EXPECT_EQ(box.label, 4);
  // Inside: minus the distance to the nearest face; outside a face: the height over it;
  // outside a corner: the distance to the corner.
  EXPECT_NEAR(piece_signed_distance(box, X * Vec3(0, 0, 0)), -0.01, 1e-12);
  EXPECT_NEAR(piece_signed_distance(box, X * Vec3(0.01, 0.005, 0.004)), -0.006, 1e-12);
  EXPECT_NEAR(piece_signed_distance(box, X * Vec3(0.05, 0, 0)), 0.02, 1e-12);
  EXPECT_NEAR(piece_signed_distance(box, X * Vec3(0.04, 0.03, 0.01)), std::sqrt(2e-4), 1e-12);
}

TEST(ConvexPiece, CapsuleDistanceIsToItsSegmentMinusTheRadius) {
  const Vec3 a(0.1, 0, 0), b(0.1, 0.2, 0.1);
  const ConvexPiece cap = capsule_piece(a, b, 0.01, 1);
  EXPECT_NEAR(cap.size.z(), 0.5 * (b - a).norm(), 1e-12);
  SplitMix64 rng(3, 9);
  for (int i = 0; i < 200; ++i) {
    const Vec3 p(rng.uniform(-0.1, 0.3), rng.uniform(-0.1, 0.3), rng.uniform(-0.1, 0.2));
    const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    EXPECT_NEAR(piece_signed_distance(cap, p), (p - (a + t * (b - a))).norm() - 0.01, 1e-12);
  }
  // A capsule of zero length is a sphere.
  const ConvexPiece ball = capsule_piece(a, a, 0.02, 0);
  EXPECT_NEAR(piece_signed_distance(ball, a + Vec3(0, 0.05, 0)), 0.03, 1e-12);
}

TEST(ConvexPiece, EllipsoidDistanceIsExactOnItsSurfaceAndForASphere) {
  const Eigen::Matrix3d R = pose({0, 0, 0.7}, {0, 0, 0}).linear();
  const ConvexPiece e = ellipsoid_piece({0, 0, 0.05}, R, {0.04, 0.02, 0.01}, 2);
  for (double u : {0.0, 0.7, 1.9, 3.0})
    for (double v : {-1.2, 0.1, 0.9}) {
      const Vec3 q(0.04 * std::cos(u) * std::cos(v), 0.02 * std::sin(u) * std::cos(v),
                   0.01 * std::sin(v));
      EXPECT_NEAR(piece_signed_distance(e, Vec3(0, 0, 0.05) + R * q), 0, 1e-12);
    }
  EXPECT_LT(piece_signed_distance(e, {0, 0, 0.05}), 0);
  EXPECT_GT(piece_signed_distance(e, {0, 0, 0.07}), 0);
  const ConvexPiece sphere =
      ellipsoid_piece({0, 0, 0}, Eigen::Matrix3d::Identity(), Vec3::Constant(0.02), 0);
  EXPECT_NEAR(piece_signed_distance(sphere, {0.05, 0, 0}), 0.03, 1e-12);
  EXPECT_NEAR(piece_signed_distance(sphere, {0.005, 0, 0}), -0.015, 1e-12);
}

TEST(ConvexPiece, HullOfABoxsCornersMeasuresAsTheBox) {
  const Eigen::Isometry3d X = pose({-0.4, 0.5, 0.2}, {0.0, -0.1, 0.3});
  const Vec3 h(0.02, 0.03, 0.015);
  std::vector<Vec3> corners;
  for (int c = 0; c < 8; ++c)
    corners.push_back(X *
                      Vec3(c & 1 ? h.x() : -h.x(), c & 2 ? h.y() : -h.y(), c & 4 ? h.z() : -h.z()));
  const ConvexPiece hull = hull_piece(corners, 3);
  const ConvexPiece box = box_piece(X, h, 3);
  // Six faces (each found once per pair of its triangles: at most twice).
  const std::vector<Eigen::Vector4d> planes = hull_planes(hull.points_P);
  EXPECT_GE(planes.size(), 6u);
  EXPECT_LE(planes.size(), 24u);
  SplitMix64 rng(5, 1);
  for (int i = 0; i < 300; ++i) {
    const Vec3 q(rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05));
    const Vec3 p = X * q;
    const double d_box = piece_signed_distance(box, p), d_hull = piece_signed_distance(hull, p);
    // Exact inside and in front of a face; a lower bound off edges and corners.
    const int outside_axes =
        (q.cwiseAbs() - h).unaryExpr([](double v) { return v > 0 ? 1.0 : 0.0; }).sum();
    if (outside_axes <= 1)
      EXPECT_NEAR(d_hull, d_box, 1e-9) << q.transpose();
    else
      EXPECT_LE(d_hull, d_box + 1e-9) << q.transpose();
    EXPECT_EQ(d_hull <= 0, d_box <= 0);
  }
}

TEST(ConvexPiece, BoundsHoldThePieceAndMoveWithIt) {
  const Eigen::Isometry3d X_NO = pose({0.2, 0.9, -0.3}, {1, 2, 3});
  const std::vector<ConvexPiece> pieces = {
      box_piece(pose({0.5, 0.1, 0}, {0.1, 0, 0}), {0.01, 0.02, 0.03}, 0),
      capsule_piece({0, 0, 0}, {0.05, 0.02, -0.01}, 0.008, 0),
      ellipsoid_piece({0, 0.1, 0}, pose({0, 0.4, 0.4}, {0, 0, 0}).linear(), {0.03, 0.01, 0.02}, 0),
      hull_piece({{0, 0, 0}, {0.02, 0, 0}, {0, 0.03, 0}, {0, 0, 0.01}, {0.01, 0.01, 0.01}}, 0)};
  SplitMix64 rng(11, 2);
  for (const ConvexPiece& piece : pieces) {
    const ConvexPiece moved = transformed(piece, X_NO);
    Eigen::Vector3d lo, hi;
    piece_bounds(moved, lo, hi);
    int inside = 0;
    for (int i = 0; i < 4000; ++i) {
      const Vec3 p =
          X_NO * Vec3(rng.uniform(-0.1, 0.2), rng.uniform(-0.1, 0.2), rng.uniform(-0.1, 0.1));
      // The moved piece measures as the original in its old frame.
      EXPECT_NEAR(piece_signed_distance(moved, p), piece_signed_distance(piece, X_NO.inverse() * p),
                  1e-9);
      if (piece_signed_distance(moved, p) <= 0) {
        ++inside;
        EXPECT_TRUE((p.array() >= lo.array() - 1e-12).all() &&
                    (p.array() <= hi.array() + 1e-12).all());
      }
    }
    EXPECT_GT(inside, 0);
  }
}

TEST(ConvexPiece, RefusesDegenerateShapes) {
  EXPECT_THROW(box_piece(Eigen::Isometry3d::Identity(), {0.01, 0, 0.01}, 0), InvalidInput);
  EXPECT_THROW(capsule_piece({0, 0, 0}, {1, 0, 0}, 0, 0), InvalidInput);
  EXPECT_THROW(ellipsoid_piece({0, 0, 0}, Eigen::Matrix3d::Identity(), {1, -1, 1}, 0),
               InvalidInput);
  EXPECT_THROW(hull_piece({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, 0), InvalidInput);
  EXPECT_THROW(hull_piece({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}}, 0), InvalidInput);  // flat
}

}  // namespace
}  // namespace partgrasp
