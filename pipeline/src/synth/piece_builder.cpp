#include "piece_builder.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "partgrasp/engine/mesh_builder.hpp"

namespace partgrasp::pieces {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kChordTol = 0.0004;   // m, a run's points off its chord
constexpr double kMaxRun = 0.025;      // m, the longest run
constexpr double kRadiusRatio = 1.1;   // the widest over the narrowest section in one run
constexpr double kCornerTol = 0.0006;  // m, a prism's corners or a box ring's sagitta

double distance_to_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

// A frame with z along `axis` (unit) and x along `x_hint` made orthogonal to it.
Eigen::Matrix3d frame_along(const Vec3& axis, const Vec3& x_hint) {
  Vec3 x = x_hint - x_hint.dot(axis) * axis;
  if (x.norm() < 1e-9) {
    Eigen::Index i = 0;
    axis.cwiseAbs().minCoeff(&i);
    x = Vec3::Unit(i) - axis(i) * axis;
  }
  x.normalize();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = axis.cross(x);
  R.col(2) = axis;
  return R;
}

double max_in(const std::vector<double>& v, std::size_t i, std::size_t j) {
  return *std::max_element(v.begin() + std::ptrdiff_t(i), v.begin() + std::ptrdiff_t(j) + 1);
}

Vec3 in_3d(const Vec2& rz, double phi) {
  return {rz.x() * std::cos(phi), rz.x() * std::sin(phi), rz.y()};
}

}  // namespace

std::vector<std::size_t> straight_runs(const std::vector<Vec3>& centreline, double tol,
                                       double max_length, const std::vector<double>& radii) {
  const std::size_t n = centreline.size();
  std::vector<std::size_t> ends{0};
  if (n < 2) return ends;
  auto fits = [&](std::size_t i, std::size_t k) {
    if ((centreline[k] - centreline[i]).norm() > max_length) return false;
    double lo = INFINITY, hi = 0;
    for (std::size_t m = i; m <= k; ++m) {
      if (distance_to_segment(centreline[m], centreline[i], centreline[k]) > tol) return false;
      if (!radii.empty()) lo = std::min(lo, radii[m]), hi = std::max(hi, radii[m]);
    }
    return radii.empty() || hi <= kRadiusRatio * lo;
  };
  std::size_t i = 0;
  while (i + 1 < n) {
    std::size_t j = i + 1;
    while (j + 1 < n && fits(i, j + 1)) ++j;
    ends.push_back(j);
    i = j;
  }
  return ends;
}

std::vector<Vec2> offset_into_material(const std::vector<Vec2>& path, double distance) {
  const std::size_t n = path.size();
  std::vector<Vec2> side_normal(n - 1);  // left of the direction of travel: into the material
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const Vec2 d = (path[i + 1] - path[i]).normalized();
    side_normal[i] = {-d.y(), d.x()};
  }
  std::vector<Vec2> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2& after = side_normal[std::min(i, n - 2)];
    const Vec2& before = side_normal[i == 0 ? 0 : i - 1];
    const Vec2 mitre = (before + after).normalized();
    out[i] = path[i] + distance * mitre / mitre.dot(after);
  }
  return out;
}

void add_prism(std::vector<ConvexPiece>& out, const Eigen::Isometry3d& X_OA, double apothem,
               double half_length, std::int32_t label) {
  if (apothem <= 1e-5 || half_length <= 1e-6) return;
  // Corners of the 2M-gon at apothem / cos(π / 2M): at most kCornerTol off the circle.
  const double half_angle = std::acos(apothem / (apothem + kCornerTol));
  const int M = std::clamp(int(std::ceil(kPi / (2 * half_angle))), 3, 16);
  const double half_width = apothem * std::tan(kPi / (2 * M));
  for (int k = 0; k < M; ++k) {
    Eigen::Isometry3d X_AB = Eigen::Isometry3d::Identity();
    X_AB.linear() = Eigen::AngleAxisd(kPi * k / M, Vec3::UnitZ()).toRotationMatrix();
    out.push_back(box_piece(X_OA * X_AB, Vec3(apothem, half_width, half_length), label));
  }
}

void add_tube(std::vector<ConvexPiece>& out, const std::vector<Vec3>& centreline,
              const std::vector<double>& radii, std::int32_t label, bool trim_start,
              bool trim_end) {
  const std::vector<std::size_t> ends = straight_runs(centreline, kChordTol, kMaxRun, radii);
  for (std::size_t r = 0; r + 1 < ends.size(); ++r) {
    const std::size_t i = ends[r], j = ends[r + 1];
    Vec3 a = centreline[i], b = centreline[j];
    const double radius = max_in(radii, i, j);
    const double length = (b - a).norm();
    if (length < 1e-9) continue;
    const Vec3 t = (b - a) / length;
    // A flat end in the open: the capsule stops short of it and a prism fills the cut, so the
    // end is flat as the mesh's cap is.
    auto cut = [&](Vec3& end, const Vec3& inward, double end_radius) {
      const double c = std::min(end_radius, 0.45 * length);
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.linear() = frame_along(t, Vec3::UnitX());
      X.translation() = end + 0.5 * c * inward;
      add_prism(out, X, end_radius, 0.5 * c, label);
      end += c * inward;
    };
    if (trim_start && r == 0) cut(a, t, radii[i]);
    if (trim_end && r + 2 == ends.size()) cut(b, -t, radii[j]);
    out.push_back(capsule_piece(a, b, radius, label));
  }
}

void add_elliptic_sweep(std::vector<ConvexPiece>& out, const std::vector<Vec3>& centreline,
                        double a, double b, const std::vector<double>& scales,
                        const Vec3& first_normal, std::int32_t label, bool trim_start,
                        bool trim_end) {
  // The chains run at offsets ±e along the longer axis, radius the shorter semi-axis: the
  // union reaches e + r = the longer semi-axis and never passes the ellipse by more than a few
  // per cent of r.
  const std::vector<CurveFrame> frames = rotation_minimizing_frames(centreline, first_normal);
  const double e = std::abs(a - b), r = std::min(a, b);
  const int chains = e < 1e-5 ? 1 : int(std::ceil(2 * e / (0.6 * r))) + 1;
  for (int c = 0; c < chains; ++c) {
    const double offset = chains == 1 ? 0.0 : -1.0 + 2.0 * c / (chains - 1);
    std::vector<Vec3> line;
    std::vector<double> radii;
    for (std::size_t k = 0; k < centreline.size(); ++k) {
      const Vec3& across = a >= b ? frames[k].normal : frames[k].binormal;
      line.push_back(centreline[k] + offset * e * scales[k] * across);
      radii.push_back(r * scales[k]);
    }
    add_tube(out, line, radii, label, trim_start, trim_end);
  }
}

void add_rounded_rectangle_sweep(std::vector<ConvexPiece>& out, const std::vector<Vec3>& centreline,
                                 double hx, double hy, double c, const std::vector<double>& scales,
                                 const Vec3& first_normal, std::int32_t label, bool trim_start,
                                 bool trim_end) {
  const double shorter = std::min(hx, hy), longer = std::max(hx, hy);
  c = std::min(c, shorter);
  const bool round = c >= 0.9 * shorter && longer - shorter <= 0.1 * shorter;
  const std::vector<CurveFrame> frames = rotation_minimizing_frames(centreline, first_normal);
  const std::vector<std::size_t> ends = straight_runs(centreline, kChordTol, kMaxRun, scales);
  // Per straight run, at the run's widest section: a round section as a 2M-gon prism; otherwise
  // exactly, as two boxes in a cross (the full width, and the full height, each short of the
  // corners) and a capsule along each corner's centre. Flat faces stay flat boxes, so a finger
  // pad on them is a patch of contacts. At a bend the runs overlap by the wedge the turn opens.
  for (std::size_t r = 0; r + 1 < ends.size(); ++r) {
    const std::size_t i = ends[r], j = ends[r + 1];
    const Vec3 a = centreline[i], b = centreline[j];
    const double length = (b - a).norm();
    if (length < 1e-9) continue;
    const Vec3 t = (b - a) / length;
    const double s = max_in(scales, i, j);
    auto overlap = [&](std::size_t other_end, bool at_start) {
      if (other_end >= ends.size()) return 0.0;
      const Vec3 o = at_start ? (a - centreline[ends[other_end]]).normalized()
                              : (centreline[ends[other_end]] - b).normalized();
      const double turn = std::acos(std::clamp(o.dot(t), -1.0, 1.0));
      return longer * s * std::tan(std::min(0.5 * turn, 1.2));
    };
    const double ext0 = r == 0 ? 0.0 : overlap(r - 1, true);
    const double ext1 = overlap(r + 2, false);
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = frame_along(t, frames[(i + j) / 2].normal);
    X.translation() = 0.5 * (a + b) + 0.5 * (ext1 - ext0) * t;
    const double half_length = 0.5 * length + 0.5 * (ext0 + ext1);
    if (round) {
      add_prism(out, X, longer * s, half_length, label);
      continue;
    }
    const double sx = hx * s, sy = hy * s, sc = c * s;
    if (sc < 1e-4) {
      out.push_back(box_piece(X, Vec3(sx, sy, half_length), label));
      continue;
    }
    if (sy - sc > 1e-5) out.push_back(box_piece(X, Vec3(sx, sy - sc, half_length), label));
    if (sx - sc > 1e-5) out.push_back(box_piece(X, Vec3(sx - sc, sy, half_length), label));
    // A corner's capsule stops one radius short of a flat end in the open.
    const double z0 = -half_length + (trim_start && r == 0 ? sc : 0.0);
    const double z1 = half_length - (trim_end && r + 2 == ends.size() ? sc : 0.0);
    for (int k = 0; k < 4; ++k) {
      const double px = (k & 1 ? 1 : -1) * (sx - sc), py = (k & 2 ? 1 : -1) * (sy - sc);
      out.push_back(
          capsule_piece(X * Vec3(px, py, z0), X * Vec3(px, py, std::max(z0, z1)), sc, label));
    }
  }
}

void add_revolved_solid(std::vector<ConvexPiece>& out, const std::vector<Vec2>& outline,
                        const LabelOfZ& label_of_z, const std::vector<double>& breaks) {
  auto radius_at = [&](double z) {
    double r = 0;
    for (std::size_t i = 0; i + 1 < outline.size(); ++i) {
      const Vec2 &p = outline[i], &q = outline[i + 1];
      if (z < std::min(p.y(), q.y()) - 1e-12 || z > std::max(p.y(), q.y()) + 1e-12) continue;
      const double dz = q.y() - p.y();
      r = std::max(r, std::abs(dz) < 1e-12 ? std::max(p.x(), q.x())
                                           : p.x() + (q.x() - p.x()) * (z - p.y()) / dz);
    }
    return r;
  };
  double z_lo = INFINITY, z_hi = -INFINITY;
  for (const Vec2& p : outline) z_lo = std::min(z_lo, p.y()), z_hi = std::max(z_hi, p.y());
  constexpr double step = 0.00025, radius_tol = 0.0015;
  const int samples = std::max(2, int(std::ceil((z_hi - z_lo) / step)) + 1);
  auto z_of = [&](int k) { return z_lo + (z_hi - z_lo) * k / (samples - 1); };
  int start = 0;
  while (start < samples - 1) {
    double r_lo = radius_at(z_of(start)), r_hi = r_lo;
    int end = start + 1;
    for (; end < samples; ++end) {
      const double r = radius_at(z_of(end));
      const bool crosses = std::any_of(breaks.begin(), breaks.end(), [&](double b) {
        return b > z_of(start) + 1e-9 && b < z_of(end) - 1e-9;
      });
      if (crosses || std::max(r_hi, r) - std::min(r_lo, r) > radius_tol ||
          z_of(end) - z_of(start) > kMaxRun)
        break;
      r_lo = std::min(r_lo, r), r_hi = std::max(r_hi, r);
    }
    end = std::max(start + 1, end - 1);
    // The band's largest radius over its closed span (its end sample included).
    for (int k = start; k <= end; ++k) r_hi = std::max(r_hi, radius_at(z_of(k)));
    const double z0 = z_of(start), z1 = z_of(end);
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = Vec3(0, 0, 0.5 * (z0 + z1));
    add_prism(out, X, r_hi, 0.5 * (z1 - z0), label_of_z(0.5 * (z0 + z1)));
    start = end;
  }
}

void add_revolved_shell(std::vector<ConvexPiece>& out, const std::vector<Vec2>& outer, double wall,
                        const LabelOfZ& label_of_z, const std::vector<double>& breaks,
                        const std::function<Vec3(const Vec3&)>& warp) {
  const std::size_t n = outer.size();
  // The wall's mid-surface: the outside offset half the wall into the material (as
  // hollow_profile offsets the whole wall), then half the wall past the rim (its round top).
  std::vector<Vec2> mid = offset_into_material(outer, 0.5 * wall);
  mid.back() += 0.5 * wall * (outer[n - 1] - outer[n - 2]).normalized();

  // The floor, out to where the outside leaves z = 0: a prism on the axis.
  {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = Vec3(0, 0, mid[0].y());
    add_prism(out, X, mid[1].x(), 0.5 * wall, label_of_z(mid[0].y()));
  }

  // The side from the floor's edge up: split where it crosses a break, then straight runs.
  std::vector<std::vector<Vec3>> pieces_of_side(1);
  for (std::size_t i = 1; i < n; ++i) {
    const Vec3 p(mid[i].x(), 0, mid[i].y());
    if (!pieces_of_side.back().empty()) {
      const Vec3 q = pieces_of_side.back().back();
      for (double b : breaks)
        if ((q.z() - b) * (p.z() - b) < 0) {
          const Vec3 x = q + (p - q) * (b - q.z()) / (p.z() - q.z());
          pieces_of_side.back().push_back(x);
          pieces_of_side.push_back({x});
        }
    }
    pieces_of_side.back().push_back(p);
  }
  for (const std::vector<Vec3>& side : pieces_of_side) {
    if (side.size() < 2) continue;
    const std::vector<std::size_t> ends = straight_runs(side, kChordTol, kMaxRun);
    auto direction = [&](std::size_t r) {  // of run r, in (r, z)
      const Vec3 d = side[ends[r + 1]] - side[ends[r]];
      return Vec2(d.x(), d.z()).normalized();
    };
    for (std::size_t r = 0; r + 1 < ends.size(); ++r) {
      const Vec3 &a3 = side[ends[r]], &b3 = side[ends[r + 1]];
      const Vec2 a(a3.x(), a3.z()), b(b3.x(), b3.z());
      const double length = (b - a).norm();
      if (length < 1e-9) continue;
      const Vec2 d = direction(r), into(-d.y(), d.x());
      auto overlap = [&](const Vec2& other) {
        const double turn = std::acos(std::clamp(other.dot(d), -1.0, 1.0));
        return 0.5 * wall * std::tan(std::min(0.5 * turn, 1.2));
      };
      const double ext0 = r == 0 ? 0.0 : overlap(direction(r - 1));
      const double ext1 = r + 2 < ends.size() ? overlap(direction(r + 1)) : 0.0;
      const Vec2 centre = 0.5 * (a + b) + 0.5 * (ext1 - ext0) * d;
      const double half_length = 0.5 * length + 0.5 * (ext0 + ext1);
      // Sectors: a flat box of the ring's chord stands off the circle by the sagitta
      // r (1 − cos(π / N)) ≤ kCornerTol at the ring's outer radius.
      const double r_out = std::max(a.x(), b.x()) + 0.5 * wall;
      const int N = std::clamp(int(std::ceil(kPi / std::acos(1.0 - kCornerTol / r_out))), 8, 96);
      const double half_width = r_out * std::tan(kPi / N);
      const double sagitta = centre.x() * (1.0 - std::cos(kPi / N));
      const std::int32_t label = label_of_z(centre.y());
      for (int k = 0; k < N; ++k) {
        const double phi = 2 * kPi * (k + 0.5) / N;
        const Vec3 radial(std::cos(phi), std::sin(phi), 0),
            tangential(-std::sin(phi), std::cos(phi), 0);
        Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
        X.linear().col(0) = into.x() * radial + into.y() * Vec3::UnitZ();
        X.linear().col(1) = tangential;
        X.linear().col(2) = d.x() * radial + d.y() * Vec3::UnitZ();
        if (X.linear().determinant() < 0) X.linear().col(1) = -tangential;
        X.translation() = in_3d(centre, phi) - 0.5 * sagitta * radial;
        const Vec3 half(0.5 * wall, half_width, half_length);
        ConvexPiece box = box_piece(X, half, label);
        if (warp) {
          std::vector<Vec3> corners;
          double moved = 0;
          for (int c = 0; c < 8; ++c) {
            const Vec3 p = X * Vec3(c & 1 ? half.x() : -half.x(), c & 2 ? half.y() : -half.y(),
                                    c & 4 ? half.z() : -half.z());
            corners.push_back(warp(p));
            moved = std::max(moved, (corners.back() - p).norm());
          }
          if (moved > 0.0002) box = hull_piece(corners, label);
        }
        out.push_back(std::move(box));
      }
    }
  }
}

}  // namespace partgrasp::pieces
