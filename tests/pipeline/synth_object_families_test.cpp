#include "partgrasp/pipeline/synth/object_families.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/mesh_builder.hpp"
#include "partgrasp/engine/tri_mesh.hpp"

namespace partgrasp {
namespace {

using Vec3 = Eigen::Vector3d;
constexpr int kSeeds = 10;

struct Box {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -Vec3::Constant(std::numeric_limits<double>::infinity());
  void add(const Vec3& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  Vec3 size() const { return hi - lo; }
  Vec3 centre() const { return 0.5 * (lo + hi); }
  bool empty() const { return !(lo.x() <= hi.x()); }
};

// The vertices of the faces carrying `label` (all faces for -1), once each.
std::vector<Vec3> part_vertices(const TriMesh& mesh, std::int32_t label = -1) {
  std::vector<char> used(mesh.num_vertices(), 0);
  for (std::size_t f = 0; f < mesh.num_faces(); ++f)
    if (label < 0 || mesh.face_labels[f] == label)
      for (std::int32_t v : mesh.faces[f]) used[v] = 1;
  std::vector<Vec3> out;
  for (std::size_t v = 0; v < used.size(); ++v)
    if (used[v]) out.push_back(mesh.vertices[v].cast<double>());
  return out;
}

Box bounds(const std::vector<Vec3>& points) {
  Box box;
  for (const Vec3& p : points) box.add(p);
  return box;
}

Box part_box(const TriMesh& mesh, std::string_view part) {
  return bounds(part_vertices(mesh, mesh.label_set.find(part)));
}

// The heights of the centroids of the faces carrying `label`.
std::vector<double> centroid_heights(const TriMesh& mesh, std::int32_t label) {
  std::vector<double> z;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f)
    if (mesh.face_labels[f] == label) {
      double sum = 0.0;
      for (std::int32_t v : mesh.faces[f]) sum += mesh.vertices[v].z();
      z.push_back(sum / 3.0);
    }
  return z;
}

double median_edge_length(const TriMesh& mesh) {
  std::vector<double> lengths;
  for (const auto& t : mesh.faces)
    for (int k = 0; k < 3; ++k)
      lengths.push_back((mesh.vertices[t[k]] - mesh.vertices[t[(k + 1) % 3]]).norm());
  std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
  return lengths[lengths.size() / 2];
}

// Six times the signed volume of each connected component (faces sharing vertices), in the
// order the components' first faces appear.
std::vector<double> component_volumes6(const TriMesh& mesh) {
  std::vector<std::int32_t> parent(mesh.num_vertices());
  for (std::size_t v = 0; v < parent.size(); ++v) parent[v] = static_cast<std::int32_t>(v);
  auto root = [&](std::int32_t v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (const auto& t : mesh.faces) {
    parent[root(t[1])] = root(t[0]);
    parent[root(t[2])] = root(t[0]);
  }
  std::vector<std::int32_t> component_of_root(mesh.num_vertices(), -1);
  std::vector<double> volumes;
  for (const auto& t : mesh.faces) {
    std::int32_t& c = component_of_root[root(t[0])];
    if (c < 0) {
      c = static_cast<std::int32_t>(volumes.size());
      volumes.push_back(0.0);
    }
    const Vec3 a = mesh.vertices[t[0]].cast<double>(), b = mesh.vertices[t[1]].cast<double>(),
               d = mesh.vertices[t[2]].cast<double>();
    volumes[c] += a.dot(b.cross(d));
  }
  return volumes;
}

// The closed components each family is made of.
std::size_t expected_components(const std::string& category) {
  if (category == "fourleg") return 9;  // torso, head, snout, neck, four legs, tail
  return 2;  // a revolved or swept body (bottle and jug: with the neck) plus cap or handle
}

std::string member(const std::string& category, std::uint64_t seed) {
  return category + " seed " + std::to_string(seed);
}

// ---------------------------------------------------------------------------------------------
// The registry.

TEST(SynthObjectFamilies, CategoriesAreTheSixSorted) {
  EXPECT_EQ(synth_categories(),
            (std::vector<std::string>{"bottle", "cup", "fourleg", "hammer", "jug", "pan"}));
}

TEST(SynthObjectFamilies, PartNamesInLabelOrder) {
  using V = std::vector<std::string>;
  EXPECT_EQ(synth_parts("bottle"), (V{"body", "neck", "cap"}));
  EXPECT_EQ(synth_parts("cup"), (V{"body", "handle"}));
  EXPECT_EQ(synth_parts("fourleg"), (V{"torso", "head", "legs", "tail"}));
  EXPECT_EQ(synth_parts("hammer"), (V{"head", "handle"}));
  EXPECT_EQ(synth_parts("jug"), (V{"body", "handle", "neck"}));
  EXPECT_EQ(synth_parts("pan"), (V{"pan", "handle"}));
}

TEST(SynthObjectFamilies, UnknownCategoryNamesTheKnownOnes) {
  for (int which = 0; which < 2; ++which) {
    try {
      if (which == 0)
        synth_parts("teapot");
      else
        make_synth_object("teapot", 0);
      FAIL() << "expected InvalidInput";
    } catch (const InvalidInput& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("'teapot'"), std::string::npos) << what;
      for (const std::string& known : synth_categories())
        EXPECT_NE(what.find(known), std::string::npos) << what;
    }
  }
  // Names are exact: no case folding, no prefix match.
  EXPECT_THROW(make_synth_object("Cup", 0), InvalidInput);
  EXPECT_THROW(make_synth_object("cu", 0), InvalidInput);
  EXPECT_THROW(make_synth_object("", 0), InvalidInput);
}

// ---------------------------------------------------------------------------------------------
// What every member of every family promises (header contract).

TEST(SynthObjectFamilies, EveryMemberIsClosedLabelledUprightAndCentred) {
  for (const std::string& category : synth_categories())
    for (std::uint64_t seed = 0; seed < kSeeds; ++seed) {
      SCOPED_TRACE(member(category, seed));
      const TriMesh mesh = make_synth_object(category, seed);
      EXPECT_NO_THROW(validate(mesh, member(category, seed)));
      const MeshCheck check = check_closed_mesh(mesh);
      EXPECT_TRUE(check.ok()) << check.problem;
      EXPECT_EQ(check.degenerate_faces, 0u);
      EXPECT_EQ(check.unmatched_edges, 0u);
      // Each component on its own is wound outward (the whole mesh's volume could hide one
      // inward component behind larger outward ones).
      const std::vector<double> volumes = component_volumes6(mesh);
      EXPECT_EQ(volumes.size(), expected_components(category));
      for (double v : volumes) EXPECT_GT(v, 0.0);

      // Labels: the part names in order, one label per face, every part used.
      const std::vector<std::string> parts = synth_parts(category);
      ASSERT_EQ(mesh.label_set.size(), static_cast<int>(parts.size()));
      for (std::size_t i = 0; i < parts.size(); ++i)
        EXPECT_EQ(mesh.label_set.entries[i].name, parts[i]);
      ASSERT_EQ(mesh.face_labels.size(), mesh.num_faces());
      std::vector<std::size_t> faces_per_part(parts.size(), 0);
      for (std::int32_t label : mesh.face_labels) {
        ASSERT_GE(label, 0);
        ASSERT_LT(label, static_cast<std::int32_t>(parts.size()));
        ++faces_per_part[label];
      }
      for (std::size_t i = 0; i < parts.size(); ++i)
        EXPECT_GT(faces_per_part[i], 20u) << "part " << parts[i];

      // Upright pose: lowest point on the table, xy box centred on the z axis.
      const Box box = bounds(part_vertices(mesh));
      EXPECT_NEAR(box.lo.z(), 0.0, 1e-6);
      EXPECT_NEAR(box.centre().x(), 0.0, 1e-6);
      EXPECT_NEAR(box.centre().y(), 0.0, 1e-6);

      // Tabletop scale, and sampled finely but not wastefully (surfels come one per vertex).
      EXPECT_GE(box.size().maxCoeff(), 0.05);
      EXPECT_LE(box.size().maxCoeff(), 0.36);
      EXPECT_GE(mesh.num_vertices(), 800u);
      EXPECT_LE(mesh.num_vertices(), 4500u);
      EXPECT_LE(mesh.num_faces(), 9000u);
      const double edge = median_edge_length(mesh);
      EXPECT_GE(edge, 0.002);
      EXPECT_LE(edge, 0.009);
    }
}

TEST(SynthObjectFamilies, SameSeedSameBytesOtherSeedOtherShape) {
  for (const std::string& category : synth_categories()) {
    SCOPED_TRACE(category);
    std::vector<Box> boxes;
    for (std::uint64_t seed = 0; seed < kSeeds; ++seed) {
      const TriMesh a = make_synth_object(category, seed);
      const TriMesh b = make_synth_object(category, seed);
      ASSERT_EQ(a.vertices.size(), b.vertices.size());
      EXPECT_TRUE(std::equal(a.vertices.begin(), a.vertices.end(), b.vertices.begin(),
                             [](const Eigen::Vector3f& p, const Eigen::Vector3f& q) {
                               return p.x() == q.x() && p.y() == q.y() && p.z() == q.z();
                             }));
      EXPECT_EQ(a.faces, b.faces);
      EXPECT_EQ(a.face_labels, b.face_labels);
      boxes.push_back(bounds(part_vertices(a)));
    }
    // Visibly different: any two members' boxes differ by more than 2 mm somewhere.
    for (int i = 0; i < kSeeds; ++i)
      for (int j = i + 1; j < kSeeds; ++j)
        EXPECT_GT((boxes[i].size() - boxes[j].size()).cwiseAbs().maxCoeff(), 0.002)
            << "seeds " << i << " and " << j;
  }
}

// ---------------------------------------------------------------------------------------------
// Sizes and category-specific geometry.

TEST(SynthObjectFamilies, CupBodyInRangeHandleOutsideOnOneSide) {
  for (std::uint64_t seed = 0; seed < kSeeds; ++seed) {
    SCOPED_TRACE(member("cup", seed));
    const TriMesh mesh = make_synth_object("cup", seed);
    const std::vector<Vec3> body = part_vertices(mesh, 0), handle = part_vertices(mesh, 1);
    const Box body_box = bounds(body);
    const Vec3 axis = body_box.centre();
    const double radius = 0.5 * body_box.size().y();  // the handle lies in the xz plane
    EXPECT_GE(body_box.size().z(), 0.07);
    EXPECT_LE(body_box.size().z(), 0.12 + 1e-5);
    EXPECT_GE(radius, 0.024);
    EXPECT_LE(radius, 0.054);
    double farthest = 0.0;
    for (const Vec3& p : handle) {
      EXPECT_GT(p.x(), axis.x());  // one side only
      EXPECT_GT(p.z(), 0.0);
      EXPECT_LT(p.z(), body_box.hi.z());
      farthest = std::max(farthest, std::hypot(p.x() - axis.x(), p.y() - axis.y()));
    }
    EXPECT_GT(farthest, radius + 0.015);  // a finger fits between handle and wall
    // The handle never pokes into the cup's cavity: no handle point is nearer the axis than
    // the inside wall at its height (the nearest body point above the floor at about that z).
    for (const Vec3& p : handle) {
      if (p.z() < 0.015) continue;
      double inside_wall = std::numeric_limits<double>::infinity();
      for (const Vec3& q : body)
        if (q.z() > 0.01 && std::abs(q.z() - p.z()) < 0.004)
          inside_wall = std::min(inside_wall, std::hypot(q.x() - axis.x(), q.y() - axis.y()));
      EXPECT_GE(std::hypot(p.x() - axis.x(), p.y() - axis.y()), inside_wall - 5e-4);
    }
  }
}

TEST(SynthObjectFamilies, JugNeckAboveBodyNarrowerWithSpoutHandleFromNeckToBody) {
  for (std::uint64_t seed = 0; seed < kSeeds; ++seed) {
    SCOPED_TRACE(member("jug", seed));
    const TriMesh mesh = make_synth_object("jug", seed);
    const std::int32_t body = 0, neck = 2;
    const std::vector<double> body_z = centroid_heights(mesh, body);
    const std::vector<double> neck_z = centroid_heights(mesh, neck);
    EXPECT_GT(*std::min_element(neck_z.begin(), neck_z.end()),
              *std::max_element(body_z.begin(), body_z.end()));
    const Box body_box = part_box(mesh, "body"), neck_box = part_box(mesh, "neck");
    const Box handle_box = part_box(mesh, "handle");
    EXPECT_GE(neck_box.hi.z(), 0.14);
    EXPECT_LE(neck_box.hi.z(), 0.20 + 0.006);
    const Vec3 axis = body_box.centre();
    const double body_radius = 0.5 * body_box.size().y();
    const double neck_radius = 0.5 * neck_box.size().y();  // across the spout's direction
    EXPECT_LT(neck_radius, body_radius - 0.005);
    // The spout: the lip reaches out on −x, opposite the handle.
    EXPECT_GT(axis.x() - neck_box.lo.x(), neck_radius + 0.005);
    EXPECT_GT(handle_box.lo.x(), axis.x());
    // The handle runs from the neck's height down to the body's.
    EXPECT_GT(handle_box.hi.z(), neck_box.lo.z());
    EXPECT_LT(handle_box.lo.z(), body_box.hi.z() - 0.03);
    EXPECT_GT(handle_box.hi.x() - axis.x(), body_radius + 0.01);
  }
}

TEST(SynthObjectFamilies, HammerLiesAlongTheTable) {
  for (std::uint64_t seed = 0; seed < kSeeds; ++seed) {
    SCOPED_TRACE(member("hammer", seed));
    const TriMesh mesh = make_synth_object("hammer", seed);
    const Box box = bounds(part_vertices(mesh));
    const Box head = part_box(mesh, "head"), handle = part_box(mesh, "handle");
    EXPECT_GT(std::max(box.size().x(), box.size().y()), 4.0 * box.size().z());
    EXPECT_GE(handle.size().x(), 0.2);
    EXPECT_LE(handle.size().x(), 0.35);
    EXPECT_NEAR(head.lo.z(), 0.0, 1e-6);
    // The handle rests near the table at its end and stays above it.
    EXPECT_GE(handle.lo.z(), -1e-6);
    EXPECT_LT(handle.lo.z(), 0.002);
    // The head crosses the handle: long along y, short along x.
    EXPECT_GT(head.size().y(), 2.0 * head.size().x());
    EXPECT_GT(handle.size().x(), 1.5 * head.size().y());
  }
}

TEST(SynthObjectFamilies, FourlegStandsOnFourLegs) {
  for (std::uint64_t seed = 0; seed < kSeeds; ++seed) {
    SCOPED_TRACE(member("fourleg", seed));
    const TriMesh mesh = make_synth_object("fourleg", seed);
    const Box torso = part_box(mesh, "torso"), head = part_box(mesh, "head");
    const Box tail = part_box(mesh, "tail"), all = bounds(part_vertices(mesh));
    const Vec3 c = torso.centre();
    int touching[2][2] = {{0, 0}, {0, 0}};  // soles on the table per quadrant around the torso
    for (const Vec3& p : part_vertices(mesh, mesh.label_set.find("legs")))
      if (p.z() < 1e-5) ++touching[p.x() > c.x()][p.y() > c.y()];
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) EXPECT_GE(touching[i][j], 6) << "quadrant " << i << j;
    EXPECT_GT(torso.lo.z(), 0.03);         // the torso is held off the table
    EXPECT_GT(head.hi.x(), torso.hi.x());  // the head in front,
    EXPECT_GT(head.hi.z(), torso.hi.z());  // raised,
    EXPECT_LT(tail.lo.x(), torso.lo.x());  // the tail behind
    EXPECT_GT(tail.lo.z(), 0.003);
    EXPECT_GE(all.size().x(), 0.1);
    EXPECT_LE(all.size().x(), 0.35);
  }
}

TEST(SynthObjectFamilies, BottleCapIsHighestNeckAboveBody) {
  for (std::uint64_t seed = 0; seed < kSeeds; ++seed) {
    SCOPED_TRACE(member("bottle", seed));
    const TriMesh mesh = make_synth_object("bottle", seed);
    const Box body = part_box(mesh, "body"), neck = part_box(mesh, "neck");
    const Box cap = part_box(mesh, "cap"), all = bounds(part_vertices(mesh));
    EXPECT_GE(all.hi.z(), 0.14);
    EXPECT_LE(all.hi.z(), 0.30 + 1e-6);
    EXPECT_EQ(cap.hi.z(), all.hi.z());
    EXPECT_GT(cap.hi.z(), neck.hi.z() + 0.001);
    EXPECT_GT(cap.lo.z(), body.hi.z());
    const std::vector<double> body_z = centroid_heights(mesh, 0),
                              neck_z = centroid_heights(mesh, 1);
    EXPECT_GT(*std::min_element(neck_z.begin(), neck_z.end()),
              *std::max_element(body_z.begin(), body_z.end()));
    EXPECT_LT(neck.size().y(), 0.7 * body.size().y());
    EXPECT_GT(cap.size().y(), neck.size().y());  // the cap fits over the neck
    EXPECT_GE(0.5 * body.size().y(), 0.027);
    EXPECT_LE(0.5 * body.size().y(), 0.045 + 1e-6);
  }
}

TEST(SynthObjectFamilies, PanIsShallowWithALongRaisedHandle) {
  for (std::uint64_t seed = 0; seed < kSeeds; ++seed) {
    SCOPED_TRACE(member("pan", seed));
    const TriMesh mesh = make_synth_object("pan", seed);
    const Box pan = part_box(mesh, "pan"), handle = part_box(mesh, "handle");
    const double radius = 0.5 * pan.size().y();
    EXPECT_GE(radius, 0.069);
    EXPECT_LE(radius, 0.095 + 0.0015);  // the rolled rim stands out a little on a flared wall
    EXPECT_NEAR(pan.lo.z(), 0.0, 1e-6);
    EXPECT_LT(pan.size().z(), 0.4 * pan.size().y());  // shallow
    EXPECT_GT(handle.lo.z(), 0.002);                  // off the table
    EXPECT_GT(handle.hi.x() - pan.hi.x(), radius);    // longer than the pan's radius
    EXPECT_GT(handle.hi.z(), handle.lo.z() + 0.015);  // rising away from the pan
    EXPECT_GT(handle.lo.x(), pan.centre().x());       // on one side
  }
}

// ---------------------------------------------------------------------------------------------
// The mesh_builder pieces the families use.

TriMesh tetrahedron() {
  TriMesh mesh;
  for (const Vec3& p : {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)})
    add_vertex(mesh, 0.1 * p);
  add_face(mesh, 0, 2, 1, 0);
  add_face(mesh, 0, 1, 3, 0);
  add_face(mesh, 0, 3, 2, 0);
  add_face(mesh, 1, 2, 3, 0);
  return mesh;
}

TEST(MeshBuilder, CheckClosedMeshFindsEachDefect) {
  const TriMesh good = tetrahedron();
  const MeshCheck ok = check_closed_mesh(good);
  EXPECT_TRUE(ok.ok()) << ok.problem;
  EXPECT_NEAR(ok.volume, 0.001 / 6.0, 1e-10);  // float vertices

  TriMesh missing = good;
  missing.faces.pop_back();
  missing.face_labels.pop_back();
  const MeshCheck open = check_closed_mesh(missing);
  EXPECT_FALSE(open.ok());
  EXPECT_EQ(open.unmatched_edges, 3u);  // the missing face's three edges lack their partner

  TriMesh flipped = good;
  for (auto& t : flipped.faces) std::swap(t[1], t[2]);
  const MeshCheck inward = check_closed_mesh(flipped);
  EXPECT_FALSE(inward.ok());
  EXPECT_EQ(inward.unmatched_edges, 0u);
  EXPECT_LT(inward.volume, 0.0);
  EXPECT_NE(inward.problem.find("volume"), std::string::npos) << inward.problem;

  TriMesh repeated = good;
  repeated.faces[0] = {0, 0, 1};
  const MeshCheck degenerate = check_closed_mesh(repeated);
  EXPECT_FALSE(degenerate.ok());
  EXPECT_GE(degenerate.degenerate_faces, 1u);
}

TEST(MeshBuilder, EllipsoidIsClosedWithNearlyTheRightVolume) {
  TriMesh mesh;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  add_ellipsoid(mesh, Vec3(0.1, -0.2, 0.3), R, Vec3(0.05, 0.03, 0.02), 24, 32, 0);
  const MeshCheck check = check_closed_mesh(mesh);
  ASSERT_TRUE(check.ok()) << check.problem;
  const double exact = 4.0 / 3.0 * std::numbers::pi * 0.05 * 0.03 * 0.02;
  EXPECT_NEAR(check.volume, exact, 0.02 * exact);
  EXPECT_LT(check.volume, exact);  // an inscribed polyhedron
  EXPECT_EQ(mesh.num_vertices(), 23u * 32u + 2u);
}

TEST(MeshBuilder, TubeAlongABentCentrelineIsClosedAndDoesNotTwist) {
  // A quarter circle of radius 0.1 in the xz plane, then a straight piece: the rotation-
  // minimising normal starts along y (the given normal less its part along the first tangent)
  // and must stay along y (a planar curve has no torsion).
  std::vector<Vec3> line;
  for (int i = 0; i <= 20; ++i) {
    const double a = 0.5 * std::numbers::pi * i / 20;
    line.emplace_back(0.1 * std::sin(a), 0, 0.1 - 0.1 * std::cos(a));
  }
  for (int i = 1; i <= 5; ++i) line.emplace_back(0.1, 0, 0.1 + 0.01 * i);
  const std::vector<CurveFrame> frames =
      rotation_minimizing_frames(line, line[1] - line[0] + Vec3::UnitY());
  for (const CurveFrame& f : frames) {
    EXPECT_NEAR(std::abs(f.normal.y()), 1.0, 1e-9);
    EXPECT_NEAR(f.tangent.dot(f.normal), 0.0, 1e-12);
    EXPECT_NEAR((f.normal.cross(f.binormal) - f.tangent).norm(), 0.0, 1e-12);
  }
  // On a helix (torsion ≠ 0) the frames stay orthonormal.
  std::vector<Vec3> helix;
  for (int i = 0; i <= 100; ++i) {
    const double a = 0.1 * i;
    helix.emplace_back(0.05 * std::cos(a), 0.05 * std::sin(a), 0.01 * a);
  }
  for (const CurveFrame& f : rotation_minimizing_frames(helix, Vec3::UnitX())) {
    EXPECT_NEAR(f.normal.norm(), 1.0, 1e-12);
    EXPECT_NEAR(f.tangent.dot(f.normal), 0.0, 1e-12);
  }

  TriMesh mesh;
  add_tube(mesh, line, std::vector<double>(line.size(), 0.01), 16, 0);
  const MeshCheck check = check_closed_mesh(mesh);
  ASSERT_TRUE(check.ok()) << check.problem;
  // Pappus: the swept volume is the section's area times the centreline's length (the
  // polygonal section is a little smaller than the circle, the chords a little shorter).
  const double length = 0.5 * std::numbers::pi * 0.1 + 0.05;
  const double exact = std::numbers::pi * 0.01 * 0.01 * length;
  EXPECT_NEAR(check.volume, exact, 0.04 * exact);
}

TEST(MeshBuilder, ResamplePolylineKeepsEndsAndEqualSteps) {
  const std::vector<Vec3> corner = {Vec3(0, 0, 0), Vec3(0.1, 0, 0), Vec3(0.1, 0.05, 0)};
  const std::vector<Vec3> out = resample_polyline(corner, 0.012);
  ASSERT_EQ(out.size(), 14u);  // 0.15 m in ceil(0.15 / 0.012) = 13 steps
  EXPECT_EQ(out.front(), corner.front());
  EXPECT_EQ(out.back(), corner.back());
  // Steps along the polyline are all 0.15 / 13; in space only the step round the corner is
  // shorter.
  for (std::size_t i = 1; i < out.size(); ++i) {
    const double d = (out[i] - out[i - 1]).norm();
    EXPECT_LE(d, 0.15 / 13 + 1e-12);
    EXPECT_GT(d, 0.7 * 0.15 / 13);
  }
}

TEST(MeshBuilder, RoundedRectangle) {
  const std::vector<Eigen::Vector2d> circle = rounded_rectangle(0.01, 0.01, 0.01, 5);
  EXPECT_EQ(circle.size(), 16u);  // shared corner ends kept once
  for (const Eigen::Vector2d& p : circle) EXPECT_NEAR(p.norm(), 0.01, 1e-12);
  const std::vector<Eigen::Vector2d> box = rounded_rectangle(0.03, 0.01, 0.002, 4);
  EXPECT_EQ(box.size(), 16u);
  double max_x = 0.0, max_y = 0.0;
  for (const Eigen::Vector2d& p : box) {
    max_x = std::max(max_x, std::abs(p.x()));
    max_y = std::max(max_y, std::abs(p.y()));
  }
  EXPECT_NEAR(max_x, 0.03, 1e-12);
  EXPECT_NEAR(max_y, 0.01, 1e-12);
}

}  // namespace
}  // namespace partgrasp
