// The families' convex pieces against their meshes: the pieces cover the surface, add no
// material where the mesh has none (a mug's inside, a handle's loop), and carry the parts'
// labels. Measured by brute force: point-to-triangle distances and ray parity over a grid of
// the mesh's faces.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "partgrasp/engine/convex_piece.hpp"
#include "partgrasp/engine/mass_properties.hpp"
#include "partgrasp/engine/random.hpp"
#include "partgrasp/pipeline/synth/object_families.hpp"

namespace partgrasp {
namespace {

using Vec3 = Eigen::Vector3d;

Vec3 vertex(const TriMesh& mesh, std::int32_t v) {
  return mesh.vertices[std::size_t(v)].cast<double>();
}

// Distance from p to triangle abc (the closest point by region, Ericson's "Real-Time Collision
// Detection" §5.1.5 reasoning, written out).
double point_triangle_distance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return ap.norm();
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return bp.norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + d1 / (d1 - d3) * ab)).norm();
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return cp.norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + d2 / (d2 - d6) * ac)).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0)
    return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();
  const double denom = 1.0 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm();
}

// The mesh's faces in a uniform grid (by their bounds), for distance and parity queries.
class FaceGrid {
 public:
  FaceGrid(const TriMesh& mesh, double cell) : mesh_(mesh), cell_(cell) {
    lo_ = Vec3::Constant(INFINITY);
    Vec3 hi = -lo_;
    for (const auto& v : mesh.vertices)
      lo_ = lo_.cwiseMin(v.cast<double>()), hi = hi.cwiseMax(v.cast<double>());
    lo_ -= Vec3::Constant(cell);
    for (int i = 0; i < 3; ++i) n_[i] = int((hi[i] - lo_[i]) / cell) + 2;
    cells_.resize(std::size_t(n_[0]) * n_[1] * n_[2]);
    for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
      Vec3 a = vertex(mesh, mesh.faces[f][0]), fl = a, fh = a;
      for (int k = 1; k < 3; ++k) {
        const Vec3 q = vertex(mesh, mesh.faces[f][k]);
        fl = fl.cwiseMin(q), fh = fh.cwiseMax(q);
      }
      const auto l = index(fl), h = index(fh);
      for (int x = l[0]; x <= h[0]; ++x)
        for (int y = l[1]; y <= h[1]; ++y)
          for (int z = l[2]; z <= h[2]; ++z) cells_[flat(x, y, z)].push_back(std::int32_t(f));
    }
  }

  // The distance to the surface if it is at most `limit`, else a value > limit.
  double distance_within(const Vec3& p, double limit) const {
    const auto l = index(p - Vec3::Constant(limit)), h = index(p + Vec3::Constant(limit));
    double best = limit + 1;
    for (int x = l[0]; x <= h[0]; ++x)
      for (int y = l[1]; y <= h[1]; ++y)
        for (int z = l[2]; z <= h[2]; ++z)
          for (std::int32_t f : cells_[flat(x, y, z)]) {
            const auto& t = mesh_.faces[std::size_t(f)];
            best =
                std::min(best, point_triangle_distance(p, vertex(mesh_, t[0]), vertex(mesh_, t[1]),
                                                       vertex(mesh_, t[2])));
          }
    return best;
  }

  // Inside by the winding number along a ray up +z (slightly tilted off the grid's axes): +1
  // for each face it leaves through, −1 for each it enters, so overlapping closed components
  // (a bottle's neck inside its cap) count once.
  bool inside(const Vec3& p) const {
    const Vec3 dir = Vec3(0.0123, 0.0071, 1.0).normalized();
    std::vector<std::int32_t> faces;
    const auto l = index(p);
    // The ray leaves the column within the mesh's height by at most 0.0142 per unit height.
    const double reach = 0.0142 * (n_[2] * cell_) + cell_;
    const auto lo = index(p - Vec3(reach, reach, 0)),
               hi = index(p + Vec3(reach, reach, n_[2] * cell_));
    for (int x = lo[0]; x <= hi[0]; ++x)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int z = l[2]; z <= hi[2]; ++z)
          for (std::int32_t f : cells_[flat(x, y, z)]) faces.push_back(f);
    std::sort(faces.begin(), faces.end());
    faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
    int winding = 0;
    for (std::int32_t f : faces) {
      const auto& t = mesh_.faces[std::size_t(f)];
      const Vec3 a = vertex(mesh_, t[0]), e1 = vertex(mesh_, t[1]) - a,
                 e2 = vertex(mesh_, t[2]) - a;
      const Vec3 h = dir.cross(e2);
      const double det = e1.dot(h);
      if (std::abs(det) < 1e-18) continue;
      const Vec3 s = p - a;
      const double u = s.dot(h) / det;
      if (u < 0 || u > 1) continue;
      const Vec3 q = s.cross(e1);
      const double v = dir.dot(q) / det;
      if (v < 0 || u + v > 1) continue;
      if (e2.dot(q) / det > 0) winding += det < 0 ? 1 : -1;  // det = −dir·(e1 × e2)
    }
    return winding > 0;
  }

 private:
  std::array<int, 3> index(const Vec3& p) const {
    std::array<int, 3> i{};
    for (int k = 0; k < 3; ++k) i[k] = std::clamp(int((p[k] - lo_[k]) / cell_), 0, n_[k] - 1);
    return i;
  }
  std::size_t flat(int x, int y, int z) const { return (std::size_t(z) * n_[1] + y) * n_[0] + x; }
  const TriMesh& mesh_;
  double cell_;
  Vec3 lo_;
  int n_[3] = {};
  std::vector<std::vector<std::int32_t>> cells_;
};

double nearest_piece(const std::vector<ConvexPiece>& pieces, const Vec3& p, std::int32_t label) {
  double best = INFINITY;
  for (const ConvexPiece& piece : pieces)
    if (label < 0 || piece.label == label) best = std::min(best, piece_signed_distance(piece, p));
  return best;
}

struct Fit {
  double covered_1mm = 0;   // fraction of vertices within 1 mm of a piece
  double worst_cover = 0;   // the largest vertex distance to the pieces, m
  double label_ok = 0;      // fraction of vertices within 1.5 mm of a piece of their label
  double inside_ok = 0;     // fraction of samples inside pieces that are in the mesh or near
  double worst_excess = 0;  // the farthest such sample off the mesh, m
  std::size_t pieces = 0;
};

constexpr double kExcessTol = 0.0025;  // m: a piece's point may stand this far off the mesh

Fit measure(const SynthMember& member) {
  const TriMesh& mesh = member.mesh;
  const std::vector<ConvexPiece>& pieces = member.pieces;
  Fit fit;
  fit.pieces = pieces.size();
  const std::vector<std::int32_t> vertex_label = vertex_labels_from_faces(mesh);
  std::size_t near = 0, labelled = 0;
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    const Vec3 p = mesh.vertices[v].cast<double>();
    const double d = nearest_piece(pieces, p, -1);
    near += d <= 0.001;
    fit.worst_cover = std::max(fit.worst_cover, d);
    labelled += nearest_piece(pieces, p, vertex_label[v]) <= 0.0015;
  }
  fit.covered_1mm = double(near) / double(mesh.vertices.size());
  fit.label_ok = double(labelled) / double(mesh.vertices.size());

  // Points inside each piece (rejection sampling in its bounds): in the mesh, or near it.
  const FaceGrid grid(mesh, 0.004);
  SplitMix64 rng(7, 0x9ECE5);
  std::size_t samples = 0, ok = 0;
  for (const ConvexPiece& piece : pieces) {
    Vec3 lo, hi;
    piece_bounds(piece, lo, hi);
    for (int s = 0, tries = 0; s < 6 && tries < 400; ++tries) {
      const Vec3 p(rng.uniform(lo.x(), hi.x()), rng.uniform(lo.y(), hi.y()),
                   rng.uniform(lo.z(), hi.z()));
      if (piece_signed_distance(piece, p) > 0) continue;
      ++s, ++samples;
      const double d = grid.distance_within(p, 0.006);
      if (d <= kExcessTol || grid.inside(p)) {
        ++ok;
      } else {
        fit.worst_excess = std::max(fit.worst_excess, std::min(d, 0.006));
      }
    }
  }
  fit.inside_ok = samples ? double(ok) / double(samples) : 0;
  return fit;
}

class FamilyPieces : public ::testing::TestWithParam<std::string> {};

TEST_P(FamilyPieces, FollowTheMeshAndCarryItsParts) {
  const std::string category = GetParam();
  const std::vector<std::string> parts = synth_parts(category);
  for (std::uint64_t seed = 0; seed < 4; ++seed) {
    const SynthMember member = make_synth_member(category, seed);
    SCOPED_TRACE(category + " seed " + std::to_string(seed));
    ASSERT_FALSE(member.pieces.empty());
    // Same mesh as make_synth_object.
    EXPECT_EQ(member.mesh.vertices, make_synth_object(category, seed).vertices);
    std::vector<int> per_part(parts.size(), 0);
    for (const ConvexPiece& p : member.pieces) {
      ASSERT_GE(p.label, 0);
      ASSERT_LT(p.label, std::int32_t(parts.size()));
      ++per_part[std::size_t(p.label)];
    }
    for (std::size_t k = 0; k < parts.size(); ++k) EXPECT_GT(per_part[k], 0) << parts[k];
    const Fit fit = measure(member);
    std::printf(
        "%-8s seed %d: %4zu pieces, vertices within 1 mm %.4f (worst %.2f mm), label %.4f, "
        "piece points on the mesh %.4f (worst %.2f mm off)\n",
        category.c_str(), int(seed), fit.pieces, fit.covered_1mm, 1e3 * fit.worst_cover,
        fit.label_ok, fit.inside_ok, 1e3 * fit.worst_excess);
    EXPECT_GE(fit.covered_1mm, 0.97);
    EXPECT_LE(fit.worst_cover, 0.003);
    EXPECT_GE(fit.label_ok, 0.99);
    EXPECT_GE(fit.inside_ok, 0.99);
  }
  // Deterministic.
  const SynthMember a = make_synth_member(category, 7), b = make_synth_member(category, 7);
  ASSERT_EQ(a.pieces.size(), b.pieces.size());
  for (std::size_t k = 0; k < a.pieces.size(); ++k) {
    EXPECT_EQ(a.pieces[k].X_OP.matrix(), b.pieces[k].X_OP.matrix());
    EXPECT_EQ(a.pieces[k].size, b.pieces[k].size);
  }
}

// The measure can fail: a mug whose pieces fill its inside (the hull of its body) or close its
// handle's loop is caught.
TEST(FamilyPiecesMeasure, CatchesPiecesThatFillHollows) {
  SynthMember mug = make_synth_member("cup", 2);
  const Fit good = measure(mug);
  ASSERT_GE(good.inside_ok, 0.99);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  const std::int32_t body = mug.mesh.label_set.find("body");
  for (std::size_t f = 0; f < mug.mesh.faces.size(); ++f)
    if (mug.mesh.face_labels[f] == body)
      for (std::int32_t v : mug.mesh.faces[f]) {
        lo = lo.cwiseMin(mug.mesh.vertices[std::size_t(v)].cast<double>());
        hi = hi.cwiseMax(mug.mesh.vertices[std::size_t(v)].cast<double>());
      }
  // A solid cylinder where the mug is hollow: many samples land in its inside.
  SynthMember filled = mug;
  for (int k = 0; k < 12; ++k)
    filled.pieces.push_back(capsule_piece({0, 0, 0.3 * hi.z()}, {0, 0, 0.7 * hi.z()},
                                          0.6 * (hi.x() - lo.x()) / 2, body));
  EXPECT_LT(measure(filled).inside_ok, 0.95);
  // A box across the handle's loop: it stands well off the mesh.
  SynthMember closed = mug;
  const std::int32_t handle = mug.mesh.label_set.find("handle");
  Eigen::Vector3d hlo = Eigen::Vector3d::Constant(INFINITY), hhi = -hlo;
  for (std::size_t f = 0; f < mug.mesh.faces.size(); ++f)
    if (mug.mesh.face_labels[f] == handle)
      for (std::int32_t v : mug.mesh.faces[f]) {
        hlo = hlo.cwiseMin(mug.mesh.vertices[std::size_t(v)].cast<double>());
        hhi = hhi.cwiseMax(mug.mesh.vertices[std::size_t(v)].cast<double>());
      }
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() =
      0.5 * (Eigen::Vector3d(hi.x(), 0, hlo.z()) + Eigen::Vector3d(hhi.x(), 0, hhi.z()));
  for (int k = 0; k < 60; ++k)
    closed.pieces.push_back(
        box_piece(X, {0.25 * (hhi.x() - hi.x()), 0.003, 0.25 * (hhi.z() - hlo.z())}, handle));
  const Fit loop = measure(closed);
  EXPECT_LT(loop.inside_ok, good.inside_ok - 0.05);
  EXPECT_GT(loop.worst_excess, 0.004);
}

INSTANTIATE_TEST_SUITE_P(Families, FamilyPieces,
                         ::testing::Values("bottle", "cup", "fourleg", "hammer", "jug", "pan"));

}  // namespace
}  // namespace partgrasp
