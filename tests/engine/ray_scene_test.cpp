// RayScene against brute force: Möller–Trumbore and ray–disc intersection in double precision
// over every primitive, on a random scene of triangles and discs (fixed seed), and depth images
// against the analytic depth of a plane and a box.
#include "partgrasp/engine/ray_scene.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <thread>
#include <vector>

#include "partgrasp/engine/error.hpp"

namespace partgrasp {
namespace {

using Vec3d = Eigen::Vector3d;
constexpr double kInf = std::numeric_limits<double>::infinity();

// A brute-force hit of one primitive: ray parameter t and how far the hit point lies from the
// primitive's border (negative when the ray misses by that much: a near miss).
struct BruteHit {
  double t = kInf;
  double border = -kInf;  // > 0 inside, < 0 outside, in metres
};

double distance_to_segment(const Vec3d& q, const Vec3d& a, const Vec3d& b) {
  const Vec3d ab = b - a;
  const double s = std::clamp((q - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (q - (a + s * ab)).norm();
}

// Möller–Trumbore on the triangle's plane; `border` is signed distance to the nearest edge.
std::optional<BruteHit> ray_triangle(const Vec3d& o, const Vec3d& d, const Vec3d& v0,
                                     const Vec3d& v1, const Vec3d& v2) {
  const Vec3d e1 = v1 - v0, e2 = v2 - v0;
  const Vec3d pv = d.cross(e2);
  const double det = e1.dot(pv);
  if (std::fabs(det) < 1e-14) return std::nullopt;  // parallel
  const double inv = 1.0 / det;
  const Vec3d tv = o - v0;
  const double u = tv.dot(pv) * inv;
  const Vec3d qv = tv.cross(e1);
  const double v = d.dot(qv) * inv;
  const double t = e2.dot(qv) * inv;
  const Vec3d q = o + t * d;
  const double edge = std::min({distance_to_segment(q, v0, v1), distance_to_segment(q, v1, v2),
                                distance_to_segment(q, v2, v0)});
  const bool inside = u >= 0 && v >= 0 && u + v <= 1;
  return BruteHit{t, inside ? edge : -edge};
}

std::optional<BruteHit> ray_disc(const Vec3d& o, const Vec3d& d, const Vec3d& c, const Vec3d& n,
                                 double r) {
  const double dn = d.dot(n);
  if (std::fabs(dn) < 1e-14) return std::nullopt;
  const double t = (c - o).dot(n) / dn;
  return BruteHit{t, r - (o + t * d - c).norm()};
}

struct Scene {
  TriMesh mesh;       // geometry 0
  SurfelCloud discs;  // geometry 1
};

// Random triangles and discs in [-1, 1]^3 (fixed seed).
Scene random_scene(int triangles, int discs, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> pos(-1.f, 1.f), size(0.1f, 0.5f), rad(0.05f, 0.25f);
  std::normal_distribution<float> gauss;
  auto unit = [&] {
    Eigen::Vector3f v(gauss(rng), gauss(rng), gauss(rng));
    return Eigen::Vector3f(v.normalized());
  };
  Scene s;
  for (int i = 0; i < triangles; ++i) {
    const Eigen::Vector3f c(pos(rng), pos(rng), pos(rng));
    const int base = static_cast<int>(s.mesh.vertices.size());
    for (int k = 0; k < 3; ++k) s.mesh.vertices.push_back(c + size(rng) * unit());
    s.mesh.faces.push_back({base, base + 1, base + 2});
  }
  for (int i = 0; i < discs; ++i)
    s.discs.push_back({pos(rng), pos(rng), pos(rng)}, unit(), rad(rng));
  return s;
}

// Every primitive's brute-force hit along o + t d with t in [t_lo, t_hi]; the first one, and
// whether the answer is fragile in float (a primitive hit or missed within `tol` of its
// border, or of the ends of the interval, or a second hit within `tol` of the first).
struct BruteFirst {
  double t = kInf;
  int geometry = -1, primitive = -1;
  bool fragile = false;
  bool any_inside = false;  // some primitive is hit strictly inside (t_lo, t_hi)
};

BruteFirst brute_first(const Scene& s, const Vec3d& o, const Vec3d& d, double t_lo, double t_hi,
                       double tol) {
  BruteFirst best;
  double second = kInf;
  const double len = d.norm();
  auto consider = [&](const std::optional<BruteHit>& h, int geometry, int primitive) {
    if (!h) return;
    const bool in_range = h->t >= t_lo && h->t <= t_hi;
    const bool near_end = std::fabs(h->t - t_lo) * len < tol || std::fabs(h->t - t_hi) * len < tol;
    if (std::fabs(h->border) < tol && h->t >= t_lo - tol && h->t <= t_hi + tol) best.fragile = true;
    if (near_end && h->border > -tol) best.fragile = true;
    if (!in_range || h->border < 0) return;
    best.any_inside = true;
    if (h->t < best.t) {
      second = best.t;
      best.t = h->t, best.geometry = geometry, best.primitive = primitive;
    } else {
      second = std::min(second, h->t);
    }
  };
  for (std::size_t f = 0; f < s.mesh.faces.size(); ++f) {
    const auto& face = s.mesh.faces[f];
    consider(ray_triangle(o, d, s.mesh.vertices[face[0]].cast<double>(),
                          s.mesh.vertices[face[1]].cast<double>(),
                          s.mesh.vertices[face[2]].cast<double>()),
             0, int(f));
  }
  for (std::size_t j = 0; j < s.discs.size(); ++j)
    consider(ray_disc(o, d, s.discs.position(j).cast<double>(), s.discs.normal(j).cast<double>(),
                      s.discs.radii[j]),
             1, int(j));
  if ((second - best.t) * len < tol) best.fragile = true;
  return best;
}

RayScene make_ray_scene(const Scene& s) {
  RayScene rs;
  EXPECT_EQ(rs.add_mesh(s.mesh), 0);
  EXPECT_EQ(rs.add_surfels(s.discs), 1);
  rs.commit();
  return rs;
}

TEST(RayScene, OccludedMatchesBruteForce) {
  const Scene s = random_scene(40, 40, 7);
  const RayScene rs = make_ray_scene(s);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> pos(-1.5f, 1.5f);
  const int count = 10000;
  std::vector<Segment> segments(count);
  for (auto& seg : segments) {
    seg.from_W = {pos(rng), pos(rng), pos(rng)};
    seg.to_W = {pos(rng), pos(rng), pos(rng)};
  }
  // A few degenerate ones: never occluded.
  segments[0].to_W = segments[0].from_W;
  segments[1].to_W = segments[1].from_W + Eigen::Vector3f(1e-4f, 0, 0);

  const float eps = 1e-3f;
  std::vector<std::uint8_t> occluded(count, 7);
  rs.occluded(segments, occluded, eps);

  int compared = 0, blocked = 0;
  for (int i = 0; i < count; ++i) {
    const Vec3d o = segments[i].from_W.cast<double>();
    const Vec3d d = segments[i].to_W.cast<double>() - o;
    const double len = d.norm();
    if (!(len > 2 * eps)) {
      EXPECT_EQ(occluded[i], 0) << "segment " << i << " is shorter than 2 epsilon";
      continue;
    }
    const BruteFirst want = brute_first(s, o, d, eps / len, 1 - eps / len, 1e-4);
    if (want.fragile) continue;
    ++compared;
    blocked += want.any_inside;
    ASSERT_EQ(occluded[i], want.any_inside ? 1 : 0) << "segment " << i;
  }
  EXPECT_GT(compared, 0.95 * count);
  // The scene is dense enough that both answers occur often.
  EXPECT_GT(blocked, compared / 10);
  EXPECT_LT(blocked, compared * 9 / 10);
}

TEST(RayScene, IntersectMatchesBruteForce) {
  const Scene s = random_scene(40, 40, 3);
  const RayScene rs = make_ray_scene(s);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> pos(-1.5f, 1.5f), scale(0.2f, 3.f);
  std::normal_distribution<float> gauss;
  const int count = 10000;
  std::vector<Eigen::Vector3f> origins(count), dirs(count);
  for (int i = 0; i < count; ++i) {
    origins[i] = {pos(rng), pos(rng), pos(rng)};
    // Aim near the scene so most rays hit; non-unit lengths check that t is in units of |d|.
    const Eigen::Vector3f target(0.5f * pos(rng), 0.5f * pos(rng), 0.5f * pos(rng));
    dirs[i] = (target - origins[i]).normalized() * scale(rng);
    if (i % 10 == 0) dirs[i] = Eigen::Vector3f(gauss(rng), gauss(rng), gauss(rng));
  }
  std::vector<RayScene::Hit> hits(count);
  rs.intersect(origins, dirs, hits);

  int compared = 0, hit_count = 0;
  for (int i = 0; i < count; ++i) {
    const Vec3d o = origins[i].cast<double>(), d = dirs[i].cast<double>();
    const BruteFirst want = brute_first(s, o, d, 0.0, kInf, 1e-4);
    if (want.fragile) continue;
    ++compared;
    const RayScene::Hit& got = hits[i];
    if (want.geometry < 0) {
      ASSERT_EQ(got.geometry, -1) << "ray " << i << ": brute force sees no hit";
      ASSERT_EQ(got.primitive, -1);
      ASSERT_TRUE(std::isinf(got.t));
      continue;
    }
    ++hit_count;
    ASSERT_EQ(got.geometry, want.geometry) << "ray " << i;
    ASSERT_EQ(got.primitive, want.primitive) << "ray " << i;
    ASSERT_NEAR(got.t, want.t, 1e-4 * std::max(1.0, want.t)) << "ray " << i;
    // The normal: unit, and for a triangle along (v1 - v0) x (v2 - v0).
    ASSERT_NEAR(got.normal_W.norm(), 1.f, 1e-5f);
    Eigen::Vector3f n_want;
    if (want.geometry == 0) {
      const auto& f = s.mesh.faces[want.primitive];
      const auto& v = s.mesh.vertices;
      n_want = (v[f[1]] - v[f[0]]).cross(v[f[2]] - v[f[0]]).normalized();
    } else {
      n_want = s.discs.normal(want.primitive);
    }
    ASSERT_GT(got.normal_W.dot(n_want), 0.999f) << "ray " << i;
  }
  EXPECT_GT(compared, 0.95 * count);
  EXPECT_GT(hit_count, compared / 4);
  EXPECT_LT(hit_count, compared);
}

TEST(RayScene, IntersectHonoursTheRange) {
  TriMesh wall;  // the square x, y in [-1, 1] at z = 2
  wall.vertices = {{-1, -1, 2}, {1, -1, 2}, {1, 1, 2}, {-1, 1, 2}};
  wall.faces = {{0, 1, 2}, {0, 2, 3}};
  RayScene rs;
  rs.add_mesh(wall);
  rs.commit();
  const std::vector<Eigen::Vector3f> o(3, Eigen::Vector3f::Zero());
  const std::vector<Eigen::Vector3f> d(3, Eigen::Vector3f(0.1f, 0.2f, 0.5f));
  std::vector<RayScene::Hit> hits(3);
  rs.intersect(std::span(o).subspan(0, 1), std::span(d).subspan(0, 1),
               std::span(hits).subspan(0, 1));
  rs.intersect(std::span(o).subspan(1, 1), std::span(d).subspan(1, 1),
               std::span(hits).subspan(1, 1), 0.f, 3.9f);
  rs.intersect(std::span(o).subspan(2, 1), std::span(d).subspan(2, 1),
               std::span(hits).subspan(2, 1), 4.1f);
  EXPECT_NEAR(hits[0].t, 4.f, 1e-5f);  // z = 0.5 t = 2
  EXPECT_EQ(hits[0].geometry, 0);
  EXPECT_EQ(hits[1].geometry, -1);
  EXPECT_EQ(hits[2].geometry, -1);
}

TEST(RayScene, SegmentEndsOnSurfacesDoNotCount) {
  SurfelCloud c;
  c.push_back({0, 0, 0}, {0, 0, 1}, 0.1f);
  TriMesh wall;  // the plane z = 1 around the origin
  wall.vertices = {{-1, -1, 1}, {1, -1, 1}, {1, 1, 1}, {-1, 1, 1}};
  wall.faces = {{0, 1, 2}, {0, 2, 3}};
  RayScene rs;
  rs.add_surfels(c);
  rs.add_mesh(wall);
  rs.commit();
  const std::vector<Segment> segs = {
      {{0, 0, 0}, {0.2f, 0, 1}},           // from the disc's centre to the wall: clear
      {{0, 0, -1}, {0, 0, 0.5f}},          // through the disc: blocked
      {{0.05f, 0, 0.5f}, {0, 0, 2}},       // through the wall: blocked
      {{0.5f, 0, 0.5f}, {0.5f, 0, 0.9f}},  // between them: clear
  };
  std::vector<std::uint8_t> occ(segs.size());
  rs.occluded(segs, occ);
  EXPECT_EQ(occ, (std::vector<std::uint8_t>{0, 1, 1, 0}));
}

// Analytic depth of a pixel ray against a plane n.x = d (camera frame).
TEST(RayScene, RenderDepthOfATiltedPlane) {
  // The plane through (0, 0, 3) with normal (0.3, -0.2, -1) in the camera frame = world frame.
  const Eigen::Vector3f n = Eigen::Vector3f(0.3f, -0.2f, -1.f).normalized();
  const Eigen::Vector3f p0(0, 0, 3);
  // Two large triangles spanning the plane well beyond the image.
  Eigen::Vector3f a = n.unitOrthogonal(), b = n.cross(a);
  TriMesh plane;
  for (const auto& [s, t] : {std::pair{-20.f, -20.f}, {20.f, -20.f}, {20.f, 20.f}, {-20.f, 20.f}})
    plane.vertices.push_back(p0 + s * a + t * b);
  plane.faces = {{0, 1, 2}, {0, 2, 3}};
  RayScene rs;
  rs.add_mesh(plane);
  rs.commit();

  Camera cam;
  cam.K = Intrinsics::square(64);
  cam.K.width = 80;  // not a multiple of the packet or tile size
  cam.K.height = 50;
  std::vector<float> depth(80 * 50);
  std::vector<std::int32_t> prim(80 * 50), geom(80 * 50);
  rs.render_depth(cam, depth, prim, geom);
  for (int row = 0; row < 50; ++row)
    for (int col = 0; col < 80; ++col) {
      const Eigen::Vector3f l = cam.pixel_ray_C(row, col);
      const float want = n.dot(p0) / n.dot(l);  // z of q = t l, l_z = 1
      const std::size_t px = std::size_t(row) * 80 + col;
      ASSERT_NEAR(depth[px], want, 1e-5f * want) << row << "," << col;
      ASSERT_EQ(geom[px], 0);
      ASSERT_TRUE(prim[px] == 0 || prim[px] == 1);
    }
}

// The first entry of a ray into an axis-aligned box (slab method); nullopt for a miss.
std::optional<double> ray_box(const Vec3d& o, const Vec3d& d, const Vec3d& lo, const Vec3d& hi) {
  double t0 = 0, t1 = kInf;
  for (int k = 0; k < 3; ++k) {
    const double a = (lo[k] - o[k]) / d[k], b = (hi[k] - o[k]) / d[k];
    t0 = std::max(t0, std::min(a, b));
    t1 = std::min(t1, std::max(a, b));
  }
  if (t0 > t1) return std::nullopt;
  return t0;
}

TriMesh box_mesh(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  TriMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.push_back(
        {i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z()});
  // Two triangles per face, each face listed by its four corners.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.faces.push_back({q[0], q[1], q[2]});
    m.faces.push_back({q[0], q[2], q[3]});
  }
  return m;
}

TEST(RayScene, RenderDepthOfABox) {
  const Eigen::Vector3f lo(-0.3f, -0.2f, 0.f), hi(0.3f, 0.25f, 0.4f);
  const TriMesh box = box_mesh(lo, hi);
  RayScene rs;
  rs.add_mesh(box);
  rs.commit();
  const Camera cam = look_at(Intrinsics::square(128), {1.2f, -0.9f, 1.1f}, {0.f, 0.f, 0.2f},
                             Eigen::Vector3f::UnitZ());
  std::vector<float> depth(128 * 128);
  std::vector<std::int32_t> prim(128 * 128);
  rs.render_depth(cam, depth, prim);

  const Eigen::Isometry3d X_WC = cam.X_WC.cast<double>();
  const Vec3d c = X_WC.translation();
  const Vec3d lo_d = lo.cast<double>(), hi_d = hi.cast<double>();
  const double tol = 1e-4;
  int hits = 0, skipped = 0;
  for (int row = 0; row < 128; ++row)
    for (int col = 0; col < 128; ++col) {
      const Vec3d l = cam.pixel_ray_C(row, col).cast<double>();
      const Vec3d d = X_WC.linear() * l;
      const std::size_t px = std::size_t(row) * 128 + col;
      // Near the silhouette the answer is fragile in float: skip pixels where a slightly larger
      // and a slightly smaller box disagree.
      const auto grown = ray_box(c, d, lo_d.array() - tol, hi_d.array() + tol);
      const auto shrunk = ray_box(c, d, lo_d.array() + tol, hi_d.array() - tol);
      if (grown.has_value() != shrunk.has_value()) {
        ++skipped;
        continue;
      }
      const auto t = ray_box(c, d, lo_d, hi_d);
      if (!t) {
        ASSERT_TRUE(std::isinf(depth[px])) << row << "," << col;
        ASSERT_EQ(prim[px], -1);
        continue;
      }
      ++hits;
      ASSERT_NEAR(depth[px], *t, 1e-5 * *t) << row << "," << col;  // t = z since l_z = 1
      // The reported face contains the hit point: its plane passes through it.
      ASSERT_GE(prim[px], 0);
      const auto& f = box.faces[prim[px]];
      const Vec3d v0 = box.vertices[f[0]].cast<double>(), v1 = box.vertices[f[1]].cast<double>(),
                  v2 = box.vertices[f[2]].cast<double>();
      const Vec3d nf = (v1 - v0).cross(v2 - v0).normalized();
      ASSERT_NEAR(nf.dot(c + *t * d - v0), 0.0, 1e-4) << row << "," << col;
    }
  EXPECT_GT(hits, 128 * 128 / 10);
  EXPECT_LT(skipped, 128 * 4 * 2);
}

TEST(RayScene, RenderDepthOfADiscFacingTheCamera) {
  SurfelCloud c;
  c.push_back({0.1f, 0.f, 2.f}, {0, 0, -1}, 0.5f);
  RayScene rs;
  rs.add_surfels(c, 0.5f);  // radius 0.25
  rs.commit();
  Camera cam;
  cam.K = Intrinsics::square(64);
  std::vector<float> depth(64 * 64);
  rs.render_depth(cam, depth);
  int inside = 0;
  for (int row = 0; row < 64; ++row)
    for (int col = 0; col < 64; ++col) {
      const Eigen::Vector3f q = 2.f * cam.pixel_ray_C(row, col);  // on the disc's plane
      const float r = (q - Eigen::Vector3f(0.1f, 0.f, 2.f)).norm();
      if (std::fabs(r - 0.25f) < 1e-4f) continue;
      const float d = depth[std::size_t(row) * 64 + col];
      if (r < 0.25f) {
        ++inside;
        ASSERT_NEAR(d, 2.f, 1e-5f);
      } else {
        ASSERT_TRUE(std::isinf(d));
      }
    }
  EXPECT_GT(inside, 100);
}

TEST(RayScene, EmptySceneHitsNothing) {
  RayScene rs;
  EXPECT_EQ(rs.add_surfels(SurfelCloud{}), 0);
  rs.commit();
  const std::vector<Segment> segs = {{{0, 0, 0}, {1, 1, 1}}};
  std::vector<std::uint8_t> occ(1, 9);
  rs.occluded(segs, occ);
  EXPECT_EQ(occ[0], 0);
  Camera cam;
  cam.K = Intrinsics::square(8);
  std::vector<float> depth(64, 0.f);
  std::vector<std::int32_t> prim(64, 5);
  rs.render_depth(cam, depth, prim);
  for (int i = 0; i < 64; ++i) {
    EXPECT_TRUE(std::isinf(depth[i]));
    EXPECT_EQ(prim[i], -1);
  }
}

TEST(RayScene, AnEmptyCloudStillTakesAnId) {
  RayScene rs;
  SurfelCloud one;
  one.push_back({0, 0, 5}, {0, 0, 1}, 1.f);
  EXPECT_EQ(rs.add_surfels(SurfelCloud{}), 0);
  EXPECT_EQ(rs.add_surfels(one), 1);
  rs.commit();
  const std::vector<Eigen::Vector3f> o = {Eigen::Vector3f::Zero()}, d = {Eigen::Vector3f::UnitZ()};
  std::vector<RayScene::Hit> hits(1);
  rs.intersect(o, d, hits);
  EXPECT_EQ(hits[0].geometry, 1);
  EXPECT_EQ(hits[0].primitive, 0);
  EXPECT_NEAR(hits[0].t, 5.f, 1e-6f);
}

TEST(RayScene, ConcurrentQueriesAgree) {
  const Scene s = random_scene(30, 30, 21);
  const RayScene rs = make_ray_scene(s);
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> pos(-1.5f, 1.5f);
  std::vector<Segment> segs(3000);
  for (auto& seg : segs) seg = {{pos(rng), pos(rng), pos(rng)}, {pos(rng), pos(rng), pos(rng)}};
  std::vector<std::uint8_t> want(segs.size());
  rs.occluded(segs, want);
  std::vector<std::vector<std::uint8_t>> got(4, std::vector<std::uint8_t>(segs.size()));
  std::vector<std::thread> threads;
  for (auto& g : got) threads.emplace_back([&rs, &segs, &g] { rs.occluded(segs, g); });
  for (auto& t : threads) t.join();
  for (const auto& g : got) EXPECT_EQ(g, want);
}

TEST(RayScene, Errors) {
  const Scene s = random_scene(3, 3, 1);
  RayScene rs;
  rs.add_mesh(s.mesh);
  std::vector<Segment> segs(2, Segment{{0, 0, 0}, {1, 0, 0}});
  std::vector<std::uint8_t> occ(2);
  EXPECT_THROW(rs.occluded(segs, occ), Error);  // before commit
  EXPECT_FALSE(rs.committed());
  EXPECT_THROW(rs.add_surfels(s.discs, 0.f), InvalidInput);
  SurfelCloud bad = s.discs;
  bad.radii[1] = -1.f;
  EXPECT_THROW(rs.add_surfels(bad), InvalidInput);
  rs.commit();
  EXPECT_TRUE(rs.committed());
  EXPECT_THROW(rs.add_mesh(s.mesh), Error);  // after commit
  EXPECT_THROW(rs.add_surfels(s.discs), Error);

  std::vector<std::uint8_t> short_out(1);
  EXPECT_THROW(rs.occluded(segs, short_out), InvalidInput);
  EXPECT_THROW(rs.occluded(segs, occ, -1.f), InvalidInput);
  segs[1].to_W.x() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(rs.occluded(segs, occ), InvalidInput);

  const std::vector<Eigen::Vector3f> o(2, Eigen::Vector3f::Zero());
  std::vector<Eigen::Vector3f> d(2, Eigen::Vector3f::UnitX());
  std::vector<RayScene::Hit> hits(1);
  EXPECT_THROW(rs.intersect(o, d, hits), InvalidInput);  // size mismatch
  hits.resize(2);
  d[1].setZero();
  EXPECT_THROW(rs.intersect(o, d, hits), InvalidInput);  // zero direction

  Camera cam;
  cam.K = Intrinsics::square(16);
  std::vector<float> depth(16 * 16 - 1);
  EXPECT_THROW(rs.render_depth(cam, depth), InvalidInput);
  depth.resize(16 * 16);
  std::vector<std::int32_t> prim(3);
  EXPECT_THROW(rs.render_depth(cam, depth, prim), InvalidInput);

  RayScene moved = std::move(rs);
  EXPECT_TRUE(moved.committed());
  EXPECT_NO_THROW(moved.render_depth(cam, depth));
}

}  // namespace
}  // namespace partgrasp
