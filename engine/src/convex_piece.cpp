#include "partgrasp/engine/convex_piece.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "partgrasp/engine/error.hpp"

namespace partgrasp {

ConvexPiece box_piece(const Eigen::Isometry3d& X_OP, const Eigen::Vector3d& half_size,
                      std::int32_t label) {
  if (!(half_size.minCoeff() > 0)) throw InvalidInput("box piece: half extents must be > 0");
  ConvexPiece p;
  p.shape = ConvexPiece::Shape::box;
  p.X_OP = X_OP;
  p.size = half_size;
  p.label = label;
  return p;
}

ConvexPiece capsule_piece(const Eigen::Vector3d& a_O, const Eigen::Vector3d& b_O, double radius,
                          std::int32_t label) {
  if (!(radius > 0)) throw InvalidInput("capsule piece: radius must be > 0");
  ConvexPiece p;
  p.shape = ConvexPiece::Shape::capsule;
  const Eigen::Vector3d axis = b_O - a_O;
  const double length = axis.norm();
  // P's z along the axis (any frame for a point).
  p.X_OP.linear() =
      length > 0 ? Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis / length)
                       .toRotationMatrix()
                 : Eigen::Matrix3d::Identity();
  p.X_OP.translation() = 0.5 * (a_O + b_O);
  p.size = Eigen::Vector3d(radius, radius, 0.5 * length);
  p.label = label;
  return p;
}

ConvexPiece ellipsoid_piece(const Eigen::Vector3d& centre_O, const Eigen::Matrix3d& R_OP,
                            const Eigen::Vector3d& semi_axes, std::int32_t label) {
  if (!(semi_axes.minCoeff() > 0)) throw InvalidInput("ellipsoid piece: semi-axes must be > 0");
  ConvexPiece p;
  p.shape = ConvexPiece::Shape::ellipsoid;
  p.X_OP.linear() = R_OP;
  p.X_OP.translation() = centre_O;
  p.size = semi_axes;
  p.label = label;
  return p;
}

ConvexPiece hull_piece(const std::vector<Eigen::Vector3d>& points_O, std::int32_t label) {
  if (points_O.size() < 4) throw InvalidInput("hull piece: needs at least 4 points");
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& q : points_O) mean += q;
  mean /= double(points_O.size());
  ConvexPiece p;
  p.shape = ConvexPiece::Shape::hull;
  p.X_OP.translation() = mean;
  for (const Eigen::Vector3d& q : points_O) p.points_P.push_back(q - mean);
  // Solid: some point stands off some face plane (coplanar points make every plane hold all).
  double extent = 0, off = 0;
  for (const Eigen::Vector3d& q : p.points_P) extent = std::max(extent, q.norm());
  for (const Eigen::Vector4d& plane : hull_planes(p.points_P))
    for (const Eigen::Vector3d& q : p.points_P)
      off = std::max(off, plane.w() - plane.head<3>().dot(q));
  if (!(off > 1e-6 * extent)) throw InvalidInput("hull piece: the points lie in one plane");
  p.label = label;
  return p;
}

ConvexPiece transformed(const ConvexPiece& piece, const Eigen::Isometry3d& X_NO) {
  ConvexPiece p = piece;
  p.X_OP = X_NO * piece.X_OP;
  return p;
}

std::vector<Eigen::Vector4d> hull_planes(const std::vector<Eigen::Vector3d>& points) {
  std::vector<Eigen::Vector4d> planes;
  const std::size_t n = points.size();
  double extent = 0;
  for (const Eigen::Vector3d& q : points) extent = std::max(extent, q.cwiseAbs().maxCoeff());
  const double eps = 1e-9 * std::max(extent, 1e-6);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      for (std::size_t k = j + 1; k < n; ++k) {
        Eigen::Vector3d normal = (points[j] - points[i]).cross(points[k] - points[i]);
        if (normal.norm() < 1e-10 * extent * extent) continue;
        normal.normalize();
        const double d = normal.dot(points[i]);
        bool above = false, below = false;
        for (const Eigen::Vector3d& q : points) {
          const double s = normal.dot(q) - d;
          above |= s > eps;
          below |= s < -eps;
        }
        if (above && below) continue;
        if (above) normal = -normal;  // every point on the plane's negative side
        planes.emplace_back(normal.x(), normal.y(), normal.z(), normal.dot(points[i]));
      }
  return planes;
}

double piece_signed_distance(const ConvexPiece& piece, const Eigen::Vector3d& p_O) {
  const Eigen::Vector3d q = piece.X_OP.inverse() * p_O;  // in P
  switch (piece.shape) {
    case ConvexPiece::Shape::box: {
      const Eigen::Vector3d d = q.cwiseAbs() - piece.size;
      return d.cwiseMax(0.0).norm() + std::min(d.maxCoeff(), 0.0);
    }
    case ConvexPiece::Shape::capsule: {
      const double h = piece.size.z();
      const Eigen::Vector3d on_axis(0, 0, std::clamp(q.z(), -h, h));
      return (q - on_axis).norm() - piece.size.x();
    }
    case ConvexPiece::Shape::ellipsoid: {
      const double k0 = q.cwiseQuotient(piece.size).norm();
      const double k1 = q.cwiseQuotient(piece.size.cwiseProduct(piece.size)).norm();
      if (k1 == 0) return -piece.size.minCoeff();  // the centre
      return k0 * (k0 - 1.0) / k1;
    }
    case ConvexPiece::Shape::hull: {
      double d = -std::numeric_limits<double>::infinity();
      for (const Eigen::Vector4d& plane : hull_planes(piece.points_P))
        d = std::max(d, plane.head<3>().dot(q) - plane.w());
      return d;
    }
  }
  return 0;
}

void piece_bounds(const ConvexPiece& piece, Eigen::Vector3d& lo_O, Eigen::Vector3d& hi_O) {
  const Eigen::Matrix3d& R = piece.X_OP.linear();
  const Eigen::Vector3d& c = piece.X_OP.translation();
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
  switch (piece.shape) {
    case ConvexPiece::Shape::box:
    case ConvexPiece::Shape::ellipsoid:
      // A box's extent along world axis i is Σ_j |R_ij| h_j; the ellipsoid's is no larger.
      half = R.cwiseAbs() * piece.size;
      break;
    case ConvexPiece::Shape::capsule:
      half = (R.col(2) * piece.size.z()).cwiseAbs() + Eigen::Vector3d::Constant(piece.size.x());
      break;
    case ConvexPiece::Shape::hull: {
      lo_O = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
      hi_O = -lo_O;
      for (const Eigen::Vector3d& q : piece.points_P) {
        const Eigen::Vector3d p = piece.X_OP * q;
        lo_O = lo_O.cwiseMin(p);
        hi_O = hi_O.cwiseMax(p);
      }
      return;
    }
  }
  lo_O = c - half;
  hi_O = c + half;
}

}  // namespace partgrasp
