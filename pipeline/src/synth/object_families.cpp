#include "partgrasp/pipeline/synth/object_families.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <string>

#include <Eigen/Geometry>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/mesh_builder.hpp"
#include "partgrasp/engine/random.hpp"

#include "piece_builder.hpp"

namespace partgrasp {
namespace {

constexpr double kPi = std::numbers::pi;
using Vec2 = Eigen::Vector2d;  // (r, z) in a profile, or (x, y) in a cross-section
using Vec3 = Eigen::Vector3d;

double degrees(double d) {
  return d * kPi / 180.0;
}

// A centreline (or, with y = 0, an (r, z) profile) built from pieces, each resampled on its own
// at steps of at most `spacing`, so the points where pieces meet are kept exactly: a straight
// lead into a wall keeps its direction up to its end, which is where the tube's cap lies.
class Path {
 public:
  Path(const Vec3& start, double spacing) : points_{start}, spacing_(spacing) {}

  void line_to(const Vec3& p) { piece({points_.back(), p}); }

  // From the current point, which must be centre + radius (cos a0 e1 + sin a0 e2), along the
  // circle to the angle a1.
  void arc(const Vec3& centre, const Vec3& e1, const Vec3& e2, double radius, double a0,
           double a1) {
    std::vector<Vec3> dense;
    constexpr int kSteps = 48;
    for (int i = 0; i <= kSteps; ++i) {
      const double a = a0 + (a1 - a0) * i / kSteps;
      dense.push_back(centre + radius * (std::cos(a) * e1 + std::sin(a) * e2));
    }
    dense.front() = points_.back();
    piece(dense);
  }

  // A curve given densely, starting at the current point.
  void curve(std::vector<Vec3> dense) {
    dense.front() = points_.back();
    piece(dense);
  }

  // A point appended as is (for rounded ends, whose rings are placed by hand).
  void append(const Vec3& p) { points_.push_back(p); }

  const Vec3& back() const { return points_.back(); }
  const std::vector<Vec3>& points() const { return points_; }

  // Cumulative arc length at each point over the total: 0 at the start, 1 at the end.
  std::vector<double> fractions() const {
    std::vector<double> s(points_.size(), 0.0);
    for (std::size_t i = 1; i < points_.size(); ++i)
      s[i] = s[i - 1] + (points_[i] - points_[i - 1]).norm();
    for (double& v : s) v /= s.back();
    return s;
  }

 private:
  void piece(const std::vector<Vec3>& dense) {
    if ((dense.back() - dense.front()).norm() < 1e-9) return;
    const std::vector<Vec3> resampled = resample_polyline(dense, spacing_);
    points_.insert(points_.end(), resampled.begin() + 1, resampled.end());
  }

  std::vector<Vec3> points_;
  double spacing_;
};

Vec3 rz(double r, double z) {
  return {r, 0.0, z};
}

// The (r, z) profile of a path built with rz() points.
std::vector<Vec2> to_profile(const Path& path) {
  std::vector<Vec2> out;
  for (const Vec3& p : path.points()) out.emplace_back(p.x(), p.z());
  return out;
}

// A solid of revolution from an outline that starts on the axis (that point is the first pole)
// and ends near it at the height of the second pole.
void add_revolved_outline(TriMesh& mesh, const Path& outline, int segments, std::int32_t label) {
  std::vector<Vec2> profile = to_profile(outline);
  const double z_start = profile.front().y(), z_end = profile.back().y();
  profile.erase(profile.begin());
  add_revolved(mesh, profile, z_start, z_end, segments, label);
}

// A curve r = r_of_z(z) for z from the current point's height to z1, densely.
std::vector<Vec3> curve_r_of_z(const std::function<double(double)>& r_of_z, double z0, double z1) {
  std::vector<Vec3> dense;
  constexpr int kSteps = 200;
  for (int i = 0; i <= kSteps; ++i) {
    const double z = z0 + (z1 - z0) * i / kSteps;
    dense.push_back(rz(r_of_z(z), z));
  }
  return dense;
}

// Cubic Hermite from (0, p0, slope m0) to (1, p1, slope m1), slopes per unit t.
double hermite(double t, double p0, double m0, double p1, double m1) {
  const double t2 = t * t, t3 = t2 * t;
  return (2 * t3 - 3 * t2 + 1) * p0 + (t3 - 2 * t2 + t) * m0 + (-2 * t3 + 3 * t2) * p1 +
         (t3 - t2) * m1;
}

// A revolved profile with its poles.
struct Revolved {
  std::vector<Vec2> profile;  // (r, z), r > 0
  double z_start = 0.0, z_end = 0.0;
};

// A hollow vessel from its outside: `outer` runs from (0, 0) on the axis out along the bottom
// and up the outside to the rim. The inside is `outer` offset by `wall` towards the material's
// inner side (mitred at the vertices), so the floor and the walls are `wall` thick, and a half
// circle joins the two at the rim. The outside must bend with radii larger than `wall` where it
// turns towards the inside (the bottom fillet).
Revolved hollow_profile(const std::vector<Vec2>& outer, double wall, double spacing) {
  const std::size_t n = outer.size();
  const std::vector<Vec2> inner = pieces::offset_into_material(outer, wall);
  Revolved out;
  out.profile.assign(outer.begin() + 1, outer.end());
  // The rim: a half circle over the wall, bulging along the last direction of travel.
  const Vec2 t = (outer[n - 1] - outer[n - 2]).normalized();
  const Vec2 mid = 0.5 * (outer[n - 1] + inner[n - 1]);
  const Vec2 across = (outer[n - 1] - mid);  // half the wall, towards the outside
  const int rim_steps = std::max(4, static_cast<int>(std::ceil(0.5 * kPi * wall / spacing)));
  for (int i = 1; i < rim_steps; ++i) {
    const double psi = kPi * i / rim_steps;
    out.profile.push_back(mid + std::cos(psi) * across + std::sin(psi) * across.norm() * t);
  }
  for (std::size_t i = n - 1; i >= 1; --i) out.profile.push_back(inner[i]);
  out.z_start = outer[0].y();
  out.z_end = inner[0].y();
  return out;
}

// Around-the-axis segment count for a ring of radius r at about `spacing` between points.
int segments_for(double r, double spacing, int lo, int hi) {
  return std::clamp(static_cast<int>(std::lround(2.0 * kPi * r / spacing)), lo, hi);
}

// Whether the cap of a tube ending at (x_cap, 0, z_cap) with a horizontal, radial tangent (its
// cap is the ellipse of half axes (half_y, half_z) in the plane x = x_cap) lies within the wall
// of a vessel whose outside has radius r_out(z) and whose wall is `wall` thick, with a margin of
// a fifth of the wall on each side.
bool cap_within_wall(double x_cap, double z_cap, double half_y, double half_z,
                     const std::function<double(double)>& r_out, double wall) {
  for (int i = 0; i < 16; ++i) {
    const double a = 2.0 * kPi * i / 16;
    const double y = half_y * std::cos(a), z = z_cap + half_z * std::sin(a);
    const double radial = std::hypot(x_cap, y);
    if (radial > r_out(z) - 0.2 * wall || radial < r_out(z) - 0.8 * wall) return false;
  }
  return true;
}

// Shrinks the cross-section (half_y, half_z) by steps of 10 % until cap_within_wall holds.
void shrink_cap_to_wall(double x_cap, double z_cap, double& half_y, double& half_z,
                        const std::function<double(double)>& r_out, double wall) {
  for (int i = 0; i < 20 && !cap_within_wall(x_cap, z_cap, half_y, half_z, r_out, wall); ++i) {
    half_y *= 0.9;
    half_z *= 0.9;
  }
}

// An ellipsoid as an inside test: (R^T (p − centre)) / semi_axes has norm < limit.
struct Ellipsoid {
  Vec3 centre;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Vec3 semi_axes;
  bool contains(const Vec3& p, double limit) const {
    return (R.transpose() * (p - centre)).cwiseQuotient(semi_axes).norm() < limit;
  }
};

// The largest radius ≤ `radius` (in steps of 10 %) at which the disc of that radius around
// `centre`, normal to `tangent`, lies well inside `host`: a tube's cap buried in the part it is
// glued to.
double radius_buried_in(const Ellipsoid& host, const Vec3& centre, const Vec3& tangent,
                        double radius) {
  const Vec3 t = tangent.normalized();
  Eigen::Index axis = 0;
  t.cwiseAbs().minCoeff(&axis);
  const Vec3 u = t.cross(Vec3::Unit(axis)).normalized(), v = t.cross(u);
  for (int step = 0; step < 30; ++step, radius *= 0.9) {
    bool inside = true;
    for (int i = 0; i < 16 && inside; ++i) {
      const double a = 2.0 * kPi * i / 16;
      inside = host.contains(centre + radius * (std::cos(a) * u + std::sin(a) * v), 0.92);
    }
    if (inside) break;
  }
  return radius;
}

// Appends a rounded end to a tube whose path ends at its current point heading along `dir`
// with cross-section scale `scale`: rings at 30°, 55° and 78° of a quarter circle of radius
// `cap_radius`, so the end reads as a dome; the flat cap closing the last ring is small.
void append_dome(Path& path, std::vector<double>& scales, const Vec3& dir, double cap_radius,
                 double scale) {
  const Vec3 end = path.back();
  for (double deg : {30.0, 55.0, 78.0}) {
    path.append(end + cap_radius * std::sin(degrees(deg)) * dir.normalized());
    scales.push_back(scale * std::cos(degrees(deg)));
  }
}

// Moves the member so its mesh's lowest point is on z = 0 and its xy bounding box is centred on the
// z axis. The shift is the float coordinates' own extremes, so the lowest vertex lands on 0 exactly
// and the box's extremes move to ± the same value.
void place_upright(SynthMember& member) {
  TriMesh& mesh = member.mesh;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const Eigen::Vector3f& v : mesh.vertices) {
    lo = lo.cwiseMin(v.cast<double>());
    hi = hi.cwiseMax(v.cast<double>());
  }
  const Vec3 shift(0.5 * (lo.x() + hi.x()), 0.5 * (lo.y() + hi.y()), lo.z());
  for (Eigen::Vector3f& v : mesh.vertices) v = (v.cast<double>() - shift).cast<float>();
  // The pieces move with it (by the float shift the vertices took, to within float rounding).
  for (ConvexPiece& p : member.pieces) p.X_OP.translation() -= shift;
}

// A handle tube in the xz plane (y = 0) on the +x side of a vessel whose axis is the z axis:
// from inside the wall at height z_top straight out, round a corner of radius `corner` down to
// x = x_out, down, round a second corner and straight back into the wall at z_bottom. The ends
// are `depth` inside the outer surface r_out(z), horizontal, so the caps sit in the wall.
// corner = half the height gives a C, smaller gives a D or a rounded rectangle.
Path handle_path(double z_top, double z_bottom, double x_out, double corner, double depth,
                 const std::function<double(double)>& r_out, double spacing) {
  const Vec3 ex = Vec3::UnitX(), ez = Vec3::UnitZ();
  Path path(rz(r_out(z_top) - depth, z_top), spacing);
  path.line_to(rz(x_out - corner, z_top));
  path.arc(rz(x_out - corner, z_top - corner), ex, ez, corner, 0.5 * kPi, 0.0);
  path.line_to(rz(x_out, z_bottom + corner));
  path.arc(rz(x_out - corner, z_bottom + corner), ex, ez, corner, 0.0, -0.5 * kPi);
  path.line_to(rz(r_out(z_bottom) - depth, z_bottom));
  return path;
}

// A vessel's handle (cup, jug): an elliptic tube (half_y across, half_z along its bend) on
// handle_path from the wall at z_top down to the wall at z_bottom, reaching out to x_out. Its
// ends are sunk half the wall deep at x_cap_top and x_cap_bottom (where the outside is), the
// section shrunk until the caps fit in the wall. `shape` sets the corners: 1 a C, smaller a D.
void add_vessel_handle(SynthMember& member, double z_top, double z_bottom, double x_cap_top,
                       double x_cap_bottom, double x_out, double reach, double shape, double half_y,
                       double half_z, const std::function<double(double)>& r_out, double wall,
                       double spacing, std::int32_t label) {
  shrink_cap_to_wall(x_cap_top - 0.5 * wall, z_top, half_y, half_z, r_out, wall);
  shrink_cap_to_wall(x_cap_bottom - 0.5 * wall, z_bottom, half_y, half_z, r_out, wall);
  const double half_span = 0.5 * (z_top - z_bottom);
  // Bends tighter than 1.6 thicknesses would fold the tube's inner side.
  const double corner =
      std::min(half_span, std::max(1.6 * half_z, shape * std::min(reach, half_span)));
  const Path path = handle_path(z_top, z_bottom, x_out, corner, 0.5 * wall, r_out, spacing);
  const std::vector<double> scales(path.points().size(), 1.0);
  add_swept(member.mesh, path.points(), ellipse_section(half_y, half_z, 12), scales, Vec3::UnitY(),
            label);
  pieces::add_elliptic_sweep(member.pieces, path.points(), half_y, half_z, scales, Vec3::UnitY(),
                             label, true, true);
}

// ---------------------------------------------------------------------------------------------
// The families. Each draws from its own SplitMix64 stream (seed, category constant) in a fixed
// order; the ranges are in the comments and in the header.

constexpr std::uint64_t kBottleStream = 0xB0771E01;
constexpr std::uint64_t kCupStream = 0xC0FFEE02;
constexpr std::uint64_t kFourlegStream = 0xF0E1E603;
constexpr std::uint64_t kHammerStream = 0x4A33E504;
constexpr std::uint64_t kJugStream = 0x1B6F1705;
constexpr std::uint64_t kPanStream = 0x9A4F1A06;

SynthMember make_bottle(std::uint64_t seed) {
  SplitMix64 rng(seed, kBottleStream);
  constexpr double spacing = 0.006;
  const double height = rng.uniform(0.14, 0.30);  // to the top of the cap
  const double radius = rng.uniform(0.028, 0.045);
  const double waist = rng.uniform(0.0, 0.12);  // relative narrowing at mid-body
  const double neck_radius = rng.uniform(0.011, 0.017);
  const double neck_length = height * rng.uniform(0.08, 0.22);
  const double shoulder_length = height * rng.uniform(0.10, 0.25);
  const double cap_height = rng.uniform(0.012, 0.022);
  const double cap_radius = neck_radius + rng.uniform(0.0015, 0.003);
  const double bead = rng.uniform() < 0.5 ? rng.uniform(0.0008, 0.0015) : 0.0;
  const double fillet = rng.uniform(0.003, 0.008);

  const double z_cap_bottom = height - cap_height;
  const double z_neck_top = height - 0.002;  // the neck's top disc, hidden in the cap
  const double z_neck = z_cap_bottom - neck_length;
  const double z_shoulder = z_neck - shoulder_length;
  auto r_body = [&](double z) {
    const double s = std::sin(kPi * z / z_shoulder);
    return radius * (1.0 - waist * s * s);
  };
  auto r_shoulder = [&](double z) {
    return hermite((z - z_shoulder) / shoulder_length, radius, 0.0, neck_radius, 0.0);
  };

  SynthMember member;
  TriMesh& mesh = member.mesh;
  const std::int32_t body = mesh.label_set.add("body");
  const std::int32_t neck = mesh.label_set.add("neck");
  const std::int32_t cap = mesh.label_set.add("cap");
  const int segments = segments_for(radius, spacing, 24, 64);

  Path outline(rz(0, 0), spacing);
  outline.line_to(rz(r_body(fillet) - fillet, 0));
  outline.arc(rz(r_body(fillet) - fillet, fillet), Vec3::UnitX(), Vec3::UnitZ(), fillet, -0.5 * kPi,
              0.0);
  outline.curve(curve_r_of_z(r_body, fillet, z_shoulder));
  outline.curve(curve_r_of_z(r_shoulder, z_shoulder, z_neck));
  if (bead > 0.0) {
    outline.line_to(rz(neck_radius, z_cap_bottom - 0.005));
    outline.line_to(rz(neck_radius + bead, z_cap_bottom - 0.004));
    outline.line_to(rz(neck_radius + bead, z_cap_bottom - 0.0025));
    outline.line_to(rz(neck_radius, z_cap_bottom - 0.0015));
  }
  outline.line_to(rz(neck_radius, z_neck_top));
  outline.line_to(rz(neck_radius / 3.0, z_neck_top));
  add_revolved_outline(mesh, outline, segments, body);
  // Above the shoulder's end (a ring of the profile) is the neck.
  label_by_plane(mesh, rz(0, z_neck), Vec3::UnitZ(), neck, body);
  pieces::add_revolved_solid(member.pieces, to_profile(outline),
                             [&](double z) { return z > z_neck ? neck : body; }, {z_neck});

  // The cap: a solid with a small chamfer below and a rounded top edge, over the neck's top.
  const double cap_fillet = rng.uniform(0.002, 0.004), chamfer = 0.0008;
  Path cap_outline(rz(0, z_cap_bottom), 0.004);
  cap_outline.line_to(rz(cap_radius - chamfer, z_cap_bottom));
  cap_outline.line_to(rz(cap_radius, z_cap_bottom + chamfer));
  cap_outline.line_to(rz(cap_radius, height - cap_fillet));
  cap_outline.arc(rz(cap_radius - cap_fillet, height - cap_fillet), Vec3::UnitX(), Vec3::UnitZ(),
                  cap_fillet, 0.0, 0.5 * kPi);
  cap_outline.line_to(rz(cap_radius / 3.0, height));
  add_revolved_outline(mesh, cap_outline, segments, cap);
  pieces::add_revolved_solid(member.pieces, to_profile(cap_outline), [&](double) { return cap; },
                             {});
  place_upright(member);
  return member;
}

SynthMember make_cup(std::uint64_t seed) {
  SplitMix64 rng(seed, kCupStream);
  constexpr double spacing = 0.0055;
  const double height = rng.uniform(0.07, 0.12);  // to the top of the rim
  const double r_top = rng.uniform(0.03, 0.05);   // outside radius at the rim
  const double r_bottom = r_top * rng.uniform(0.8, 1.0);
  const double bulge = rng.uniform(-0.002, 0.003);
  const double wall = rng.uniform(0.0045, 0.006);
  const double fillet = wall + rng.uniform(0.002, 0.006);
  const int style = static_cast<int>(rng.below(3));  // 0: C arc, 1: D, 2: rounded rectangle
  double half_z = rng.uniform(0.004, 0.0065);        // handle thickness in its plane
  double half_y = half_z * rng.uniform(1.0, 1.4);    // and across (a flattened band)
  const double z_top = height * rng.uniform(0.70, 0.84);
  const double z_bottom = height * rng.uniform(0.20, 0.36);
  const double reach = rng.uniform(0.018, 0.032);  // from the widest wall to the handle's axis

  const double z_side = height - 0.5 * wall;  // where the outside meets the rim
  auto r_out = [&](double z) {
    const double t = z / z_side;
    return r_bottom + (r_top - r_bottom) * t + bulge * std::sin(kPi * t);
  };

  SynthMember member;
  TriMesh& mesh = member.mesh;
  const std::int32_t body = mesh.label_set.add("body");
  const std::int32_t handle = mesh.label_set.add("handle");

  Path outside(rz(0, 0), spacing);
  outside.line_to(rz(r_out(fillet) - fillet, 0));
  outside.arc(rz(r_out(fillet) - fillet, fillet), Vec3::UnitX(), Vec3::UnitZ(), fillet, -0.5 * kPi,
              0.0);
  outside.curve(curve_r_of_z(r_out, fillet, z_side));
  const Revolved cup = hollow_profile(to_profile(outside), wall, spacing);
  add_revolved(mesh, cup.profile, cup.z_start, cup.z_end,
               segments_for(std::max(r_top, r_bottom), spacing, 24, 64), body);
  pieces::add_revolved_shell(member.pieces, to_profile(outside), wall, [&](double) { return body; },
                             {});

  // The handle's ends sit half the wall deep, where the cap fits between inside and outside.
  double widest = 0.0;
  for (int i = 0; i <= 32; ++i)
    widest = std::max(widest, r_out(z_bottom + (z_top - z_bottom) * i / 32));
  const double shape = style == 0 ? 1.0 : style == 1 ? 0.6 : 0.35;
  add_vessel_handle(member, z_top, z_bottom, r_out(z_top), r_out(z_bottom), widest + reach, reach,
                    shape, half_y, half_z, r_out, wall, spacing, handle);
  place_upright(member);
  return member;
}

SynthMember make_fourleg(std::uint64_t seed) {
  SplitMix64 rng(seed, kFourlegStream);
  constexpr double spacing = 0.0055;
  const double a = rng.uniform(0.05, 0.085);           // torso half length (x)
  const double b = rng.uniform(0.022, 0.036);          // half width (y)
  const double c = rng.uniform(0.025, 0.038);          // half height (z)
  const double leg_length = rng.uniform(0.035, 0.08);  // torso centre height − c
  const double zc = leg_length + c;
  const Ellipsoid torso{Vec3(0, 0, zc), Eigen::Matrix3d::Identity(), Vec3(a, b, c)};

  SynthMember member;
  TriMesh& mesh = member.mesh;
  const std::int32_t torso_label = mesh.label_set.add("torso");
  const std::int32_t head_label = mesh.label_set.add("head");
  const std::int32_t legs_label = mesh.label_set.add("legs");
  const std::int32_t tail_label = mesh.label_set.add("tail");

  auto ellipsoid = [&](const Ellipsoid& e, std::int32_t label) {
    const double around = std::max(e.semi_axes.y(), e.semi_axes.z());
    const int bands = std::clamp(
        static_cast<int>(std::lround(0.5 * kPi * (e.semi_axes.x() + around) / spacing)), 8, 48);
    add_ellipsoid(mesh, e.centre, e.R, e.semi_axes, bands, segments_for(around, spacing, 12, 48),
                  label);
    member.pieces.push_back(ellipsoid_piece(e.centre, e.R, e.semi_axes, label));
  };
  ellipsoid(torso, torso_label);

  // Legs: straight from inside the torso down to a short vertical foot whose flat cap is the
  // sole on z = 0 (the end tangent is the last segment's, so the sole is level).
  const double leg_radius_drawn = rng.uniform(0.007, 0.012);
  const double x_front = a * rng.uniform(0.42, 0.55), x_back = a * rng.uniform(0.42, 0.55);
  const double splay_front = rng.uniform(-0.004, 0.01), splay_back = rng.uniform(-0.01, 0.004);
  const double y_leg = 0.4 * b;
  for (int leg = 0; leg < 4; ++leg) {
    const bool front = leg < 2;
    const double side = leg % 2 == 0 ? 1.0 : -1.0;
    const Vec3 top((front ? x_front : -x_back), side * y_leg, zc);
    const Vec3 foot =
        top + Vec3(front ? splay_front : splay_back, side * 0.003, 0) - Vec3(0, 0, zc - 0.012);
    const double radius = radius_buried_in(torso, top, foot - top, leg_radius_drawn);
    Path path(top, spacing);
    path.line_to(foot);
    path.line_to(Vec3(foot.x(), foot.y(), 0.0));
    std::vector<double> radii;
    for (double s : path.fractions()) radii.push_back(radius * (1.0 - 0.2 * s));
    add_tube(mesh, path.points(), radii, 12, legs_label);
    pieces::add_tube(member.pieces, path.points(), radii, legs_label, false, true);  // the sole
  }

  // Head on a short neck: an ellipsoid pitched about y, a snout in front; the neck's cap is
  // buried in the torso, its other end at the head's centre. The neck is labelled head.
  const double hx = rng.uniform(0.022, 0.034), hy = rng.uniform(0.015, 0.024),
               hz = rng.uniform(0.016, 0.025);
  const double pitch = degrees(rng.uniform(-20.0, 10.0));  // positive: nose up
  const Vec3 head_centre(a + hx * rng.uniform(0.3, 0.7), 0, zc + c + hz * rng.uniform(0.3, 0.9));
  const Eigen::Matrix3d R_head = Eigen::AngleAxisd(-pitch, Vec3::UnitY()).toRotationMatrix();
  const Ellipsoid head{head_centre, R_head, Vec3(hx, hy, hz)};
  ellipsoid(head, head_label);
  const Ellipsoid snout{head_centre + R_head * Vec3(0.75 * hx, 0, -0.25 * hz), R_head,
                        Vec3(0.55 * hx, 0.6 * hy, 0.5 * hz)};
  ellipsoid(snout, head_label);
  const Vec3 neck_start(0.55 * a, 0, zc + 0.25 * c);
  double neck_radius = std::min(rng.uniform(0.009, 0.015), 0.6 * std::min(hy, hz));
  neck_radius = radius_buried_in(torso, neck_start, head_centre - neck_start, neck_radius);
  neck_radius = radius_buried_in(head, head_centre, head_centre - neck_start, neck_radius);
  Path neck(neck_start, spacing);
  neck.line_to(head_centre);
  const std::vector<double> neck_radii(neck.points().size(), neck_radius);
  add_tube(mesh, neck.points(), neck_radii, 12, head_label);
  pieces::add_tube(member.pieces, neck.points(), neck_radii, head_label, false, false);

  // Tail: a tapering curve (quadratic Bézier) out of the back, drooping or raised.
  const double tail_length = rng.uniform(0.04, 0.09);
  double lift = degrees(rng.uniform(-20.0, 55.0));
  const Vec3 tail_start(-0.75 * a, 0, zc + 0.2 * c);
  double tail_radius = std::min(rng.uniform(0.004, 0.007), 0.3 * std::min(b, c));
  // Keep the tip off the table: at least 5 mm of clearance below it.
  lift = std::max(
      lift, std::asin(std::clamp((tail_radius + 0.005 - tail_start.z()) / tail_length, -1.0, 1.0)));
  const Vec3 tail_end =
      tail_start + Vec3(-0.25 * a - tail_length * std::cos(lift), 0, tail_length * std::sin(lift));
  const Vec3 tail_control(-a - 0.2 * tail_length, 0, tail_start.z() + 0.1 * tail_length);
  tail_radius = radius_buried_in(torso, tail_start, tail_control - tail_start, tail_radius);
  std::vector<Vec3> bezier;
  for (int i = 0; i <= 40; ++i) {
    const double t = i / 40.0;
    bezier.push_back((1 - t) * (1 - t) * tail_start + 2 * (1 - t) * t * tail_control +
                     t * t * tail_end);
  }
  Path tail(tail_start, spacing);
  tail.curve(bezier);
  std::vector<double> tail_radii;
  for (double s : tail.fractions()) tail_radii.push_back(tail_radius * (1.0 - 0.55 * s));
  const std::vector<Vec3>& tp = tail.points();
  const Vec3 tip_dir = tp[tp.size() - 1] - tp[tp.size() - 2];
  // Capsules end in a half sphere of the tip's radius, which is what the dome approximates.
  pieces::add_tube(member.pieces, tail.points(), tail_radii, tail_label, false, false);
  append_dome(tail, tail_radii, tip_dir, tail_radii.back(), tail_radii.back());
  add_tube(mesh, tail.points(), tail_radii, 8, tail_label);

  place_upright(member);
  return member;
}

SynthMember make_hammer(std::uint64_t seed) {
  SplitMix64 rng(seed, kHammerStream);
  constexpr double spacing = 0.005;
  const double handle_length = rng.uniform(0.2, 0.33);  // head centre to the handle's end
  const double head_length = rng.uniform(0.08, 0.13);   // along y
  const bool round_head = rng.uniform() < 0.35;         // a mallet-like cylinder
  const double head_half_z = rng.uniform(0.011, 0.016);
  const double head_half_x = round_head ? head_half_z : rng.uniform(0.011, 0.016);
  const double head_corner =
      round_head ? head_half_z : std::min(head_half_x, head_half_z) * rng.uniform(0.15, 0.4);
  const double peen = rng.uniform(0.55, 1.0);  // relative size of the head's back end
  const double grip_half_y = rng.uniform(0.011, 0.016);
  const double grip_half_z = std::min(grip_half_y * rng.uniform(0.65, 0.85), head_half_z - 0.003);
  const double neck_scale = rng.uniform(0.7, 0.9);  // the handle narrows towards the head
  const double end_scale = rng.uniform(0.95, 1.12);

  SynthMember member;
  TriMesh& mesh = member.mesh;
  const std::int32_t head = mesh.label_set.add("head");
  const std::int32_t handle = mesh.label_set.add("handle");

  // Head: a bar along y through (0, 0, head_half_z), lying on its side; the striking face at
  // −y, the (possibly smaller) back end at +y, both bevelled.
  const double y0 = -0.5 * head_length, y1 = 0.5 * head_length, bevel = 0.002;
  std::vector<Vec3> head_line;
  std::vector<double> head_scales;
  auto head_scale = [&](double y) {
    const double t = std::max(0.0, y / y1);
    return 1.0 + (peen - 1.0) * t * t;
  };
  head_line.emplace_back(0, y0, head_half_z);
  head_scales.push_back(0.85);
  const int steps = std::max(2, static_cast<int>(std::ceil((y1 - y0 - 2 * bevel) / spacing)));
  for (int i = 0; i <= steps; ++i) {
    const double y = y0 + bevel + (y1 - y0 - 2 * bevel) * i / steps;
    head_line.emplace_back(0, y, head_half_z);
    head_scales.push_back(head_scale(y));
  }
  head_line.emplace_back(0, y1, head_half_z);
  head_scales.push_back(0.85 * peen);
  add_swept(mesh, head_line, rounded_rectangle(head_half_x, head_half_z, head_corner, 5),
            head_scales, Vec3::UnitX(), head);
  pieces::add_rounded_rectangle_sweep(member.pieces, head_line, head_half_x, head_half_z,
                                      head_corner, head_scales, Vec3::UnitX(), head, true, true);

  // Handle: an oval tube from the head's centre along +x, tilted down so its rounded end rests
  // on the table as the head does.
  const Vec3 start(0, 0, head_half_z);
  const Vec3 end(handle_length, 0, grip_half_z * end_scale + 0.0005);
  Path path(start, spacing);
  path.line_to(end);
  std::vector<double> scales;
  for (double s : path.fractions()) {
    const double t = std::clamp((s - 0.3) / 0.4, 0.0, 1.0);
    scales.push_back(neck_scale + (end_scale - neck_scale) * t * t * (3 - 2 * t));
  }
  // The pieces' capsules end in half spheres, which is what the dome approximates.
  pieces::add_elliptic_sweep(member.pieces, path.points(), grip_half_y, grip_half_z, scales,
                             Vec3::UnitY(), handle, false, false);
  append_dome(path, scales, end - start, grip_half_z * end_scale, end_scale);
  add_swept(mesh, path.points(), ellipse_section(grip_half_y, grip_half_z, 16), scales,
            Vec3::UnitY(), handle);
  place_upright(member);
  return member;
}

SynthMember make_jug(std::uint64_t seed) {
  SplitMix64 rng(seed, kJugStream);
  constexpr double spacing = 0.0075;
  const double height = rng.uniform(0.14, 0.20);  // to the top of the lip
  const double r_max = rng.uniform(0.042, 0.06);  // the belly
  const double z_belly = height * rng.uniform(0.30, 0.42);
  const double r_foot = r_max * rng.uniform(0.72, 0.9);
  const double r_neck = std::max(0.024, r_max * rng.uniform(0.5, 0.65));
  const double neck_height = rng.uniform(0.022, 0.034);  // the straight part of the neck
  const double lip_height = rng.uniform(0.01, 0.018);
  const double lip_flare = rng.uniform(0.002, 0.006);
  const double wall = rng.uniform(0.004, 0.0055);
  const double fillet = wall + rng.uniform(0.002, 0.005);
  const double spout = r_neck * rng.uniform(0.45, 0.7);  // how far the spout reaches out
  double half_z = rng.uniform(0.0045, 0.0065);
  double half_y = half_z * rng.uniform(1.0, 1.5);
  const double reach = rng.uniform(0.016, 0.03);
  const double shape = rng.uniform(0.5, 1.0);

  const double z_side = height - 0.5 * wall;
  const double z_lip = height - lip_height;
  const double z_neck = z_lip - neck_height;  // the neck starts here
  auto r_out = [&](double z) {
    if (z < z_belly) return hermite(z / z_belly, r_foot, 1.5 * (r_max - r_foot), r_max, 0.0);
    if (z < z_neck) return hermite((z - z_belly) / (z_neck - z_belly), r_max, 0.0, r_neck, 0.0);
    if (z < z_lip) return r_neck;
    const double t = (z - z_lip) / (z_side - z_lip);
    return r_neck + lip_flare * t * t;
  };

  SynthMember member;
  TriMesh& mesh = member.mesh;
  const std::int32_t body = mesh.label_set.add("body");
  const std::int32_t handle = mesh.label_set.add("handle");
  const std::int32_t neck = mesh.label_set.add("neck");

  Path outside(rz(0, 0), spacing);
  outside.line_to(rz(r_out(fillet) - fillet, 0));
  outside.arc(rz(r_out(fillet) - fillet, fillet), Vec3::UnitX(), Vec3::UnitZ(), fillet, -0.5 * kPi,
              0.0);
  outside.curve(curve_r_of_z(r_out, fillet, z_belly));
  outside.curve(curve_r_of_z(r_out, z_belly, z_neck));
  outside.line_to(rz(r_neck, z_lip));
  outside.curve(curve_r_of_z(r_out, z_lip, z_side));
  const Revolved jug = hollow_profile(to_profile(outside), wall, spacing);
  const std::size_t first_vertex = mesh.vertices.size();
  add_revolved(mesh, jug.profile, jug.z_start, jug.z_end, segments_for(r_max, spacing, 24, 64),
               body);
  label_by_plane(mesh, rz(0, z_neck), Vec3::UnitZ(), neck, body);

  // The spout: the lip pulled out towards −x, growing with height from the neck's middle. The
  // shift f depends on (θ, z) only, so inside and outside move together; with |∂f/∂x| ≤
  // 0.75 spout / r < 1 the map stays one-to-one, so the surface does not fold.
  const double z_spout = z_neck + 0.5 * neck_height, z_top = height;
  auto spout_shift = [&](const Vec3& p) {
    if (p.z() <= z_spout) return 0.0;
    const double r = std::hypot(p.x(), p.y());
    const double toward = r > 0.0 ? std::max(0.0, -p.x() / r) : 0.0;  // −cos θ
    const double t = (p.z() - z_spout) / (z_top - z_spout);
    return spout * t * t * toward * toward * toward;
  };
  for (std::size_t v = first_vertex; v < mesh.vertices.size(); ++v) {
    Eigen::Vector3f& p = mesh.vertices[v];
    p.x() -= static_cast<float>(spout_shift(p.cast<double>()));
  }
  pieces::add_revolved_shell(
      member.pieces, to_profile(outside), wall, [&](double z) { return z > z_neck ? neck : body; },
      {z_neck}, [&](const Vec3& p) { return Vec3(p.x() - spout_shift(p), p.y(), p.z()); });

  // Handle from the neck's straight part down to the belly.
  const double z_top_end = z_neck + 0.5 * neck_height;
  add_vessel_handle(member, z_top_end, z_belly, r_neck, r_max, r_max + reach, reach, shape, half_y,
                    half_z, r_out, wall, spacing, handle);
  place_upright(member);
  return member;
}

SynthMember make_pan(std::uint64_t seed) {
  SplitMix64 rng(seed, kPanStream);
  constexpr double spacing = 0.0075;
  const double r_top = rng.uniform(0.07, 0.095);  // outside radius at the rim
  const double depth = rng.uniform(0.03, 0.05);
  const double flare = degrees(rng.uniform(8.0, 30.0));  // the side wall's lean outward
  const double wall = rng.uniform(0.0045, 0.006);
  const double fillet = wall + rng.uniform(0.004, 0.01);
  double half_y = rng.uniform(0.008, 0.012);  // handle half width
  double half_z = rng.uniform(0.005, 0.008);  // handle half height
  const double corner = std::min(half_y, half_z) * rng.uniform(0.5, 1.0);
  const double handle_length = r_top * rng.uniform(1.15, 1.5);  // its straight part
  const double rise = degrees(rng.uniform(5.0, 18.0));
  const double bend = half_z * rng.uniform(1.8, 2.6);
  const double end_scale = rng.uniform(0.85, 1.15);
  const double attach = rng.uniform(0.4, 0.6);  // where on the side wall, bottom to top

  // Outside: the floor, a fillet, the straight side wall up to the rim.
  const Vec2 wall_dir(std::sin(flare), std::cos(flare));
  const Vec2 wall_out(std::cos(flare), -std::sin(flare));  // outward normal of the side wall
  const double z_side = depth - 0.5 * wall;
  const double wall_start_z = fillet - fillet * std::sin(flare);
  const double wall_length = (z_side - wall_start_z) / std::cos(flare);
  const double x_fillet = r_top - fillet * std::cos(flare) - wall_length * std::sin(flare);
  const Vec2 wall_start(x_fillet + fillet * std::cos(flare), wall_start_z);

  SynthMember member;
  TriMesh& mesh = member.mesh;
  const std::int32_t pan = mesh.label_set.add("pan");
  const std::int32_t handle = mesh.label_set.add("handle");

  Path outside(rz(0, 0), spacing);
  outside.line_to(rz(x_fillet, 0));
  outside.arc(rz(x_fillet, fillet), Vec3::UnitX(), Vec3::UnitZ(), fillet, -0.5 * kPi, -flare);
  const Vec2 rim = wall_start + wall_length * wall_dir;
  outside.line_to(rz(rim.x(), rim.y()));
  const Revolved body = hollow_profile(to_profile(outside), wall, spacing);
  add_revolved(mesh, body.profile, body.z_start, body.z_end, segments_for(r_top, spacing, 32, 96),
               pan);
  pieces::add_revolved_shell(member.pieces, to_profile(outside), wall, [&](double) { return pan; },
                             {});

  // Handle: out of the side wall along its normal (so the cap lies flat in the wall, half the
  // wall deep), bending up to `rise` above horizontal, straight, then a rounded end. The cap's
  // extent along the wall must stay on the straight part; its width across is small against
  // the pan's radius, so the wall's curvature is no issue.
  double s_attach = attach * wall_length;
  half_z = std::min({half_z, s_attach - 0.003, wall_length - s_attach - 0.003});
  const Vec2 on_wall = wall_start + s_attach * wall_dir;
  const Vec3 out3(wall_out.x(), 0, wall_out.y());
  Path path(rz(on_wall.x(), on_wall.y()) - 0.5 * wall * out3, spacing);
  path.line_to(rz(on_wall.x(), on_wall.y()) + 0.004 * out3);
  // Turning counter-clockwise in the xz plane from the normal's angle (−flare) to +rise.
  const Vec3 bend_centre = path.back() + bend * Vec3(std::sin(flare), 0, std::cos(flare));
  path.arc(bend_centre, Vec3::UnitX(), Vec3::UnitZ(), bend, -flare - 0.5 * kPi, rise - 0.5 * kPi);
  const Vec3 dir(std::cos(rise), 0, std::sin(rise));
  path.line_to(path.back() + handle_length * dir);
  std::vector<double> scales;
  const std::vector<double> s = path.fractions();
  for (double f : s) scales.push_back(1.0 + (end_scale - 1.0) * f);
  append_dome(path, scales, dir, half_z * end_scale, end_scale);
  // The pieces follow the dome ring by ring, as the mesh does.
  pieces::add_rounded_rectangle_sweep(member.pieces, path.points(), half_y, half_z, corner, scales,
                                      Vec3::UnitY(), handle, true, false);
  add_swept(mesh, path.points(), rounded_rectangle(half_y, half_z, corner, 4), scales,
            Vec3::UnitY(), handle);
  place_upright(member);
  return member;
}

struct Family {
  const char* name;
  std::array<const char*, 4> parts;  // in label order; unused entries are null
  SynthMember (*make)(std::uint64_t);
};
// Sorted by name.
constexpr Family kFamilies[] = {
    {"bottle", {"body", "neck", "cap", nullptr}, make_bottle},
    {"cup", {"body", "handle", nullptr, nullptr}, make_cup},
    {"fourleg", {"torso", "head", "legs", "tail"}, make_fourleg},
    {"hammer", {"head", "handle", nullptr, nullptr}, make_hammer},
    {"jug", {"body", "handle", "neck", nullptr}, make_jug},
    {"pan", {"pan", "handle", nullptr, nullptr}, make_pan},
};

const Family& find_family(std::string_view category) {
  for (const Family& f : kFamilies)
    if (category == f.name) return f;
  std::string known;
  for (const Family& f : kFamilies) known += (known.empty() ? "" : ", ") + std::string(f.name);
  throw InvalidInput("synth object category '" + std::string(category) +
                     "' is unknown, expected one of: " + known);
}

}  // namespace

std::vector<std::string> synth_categories() {
  std::vector<std::string> names;
  for (const Family& f : kFamilies) names.emplace_back(f.name);
  return names;
}

std::vector<std::string> synth_parts(std::string_view category) {
  std::vector<std::string> parts;
  for (const char* part : find_family(category).parts)
    if (part != nullptr) parts.emplace_back(part);
  return parts;
}

SynthMember make_synth_member(std::string_view category, std::uint64_t seed) {
  return find_family(category).make(seed);
}

TriMesh make_synth_object(std::string_view category, std::uint64_t seed) {
  return find_family(category).make(seed).mesh;
}

}  // namespace partgrasp
