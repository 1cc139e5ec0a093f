// load_surfels: from what a user names to a cloud ready for projection.
#include <cmath>

#include <gtest/gtest.h>

#include "partgrasp/engine/builtin_shapes.hpp"
#include "partgrasp/engine/cloud_io.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/load_input.hpp"
#include "partgrasp/engine/mesh_io.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

TEST(LoadInput, BuiltinMugBecomesLabelledVertexSurfels) {
  const LoadedInput in = load_surfels("builtin:mug");
  const TriMesh mesh = make_builtin_shape("mug");
  EXPECT_EQ(in.kind, "builtin");
  EXPECT_EQ(in.cloud.size(), mesh.num_vertices());
  ASSERT_TRUE(in.cloud.has_labels());
  EXPECT_EQ(in.cloud.label_set.find("handle"), 1);
  EXPECT_NEAR(in.surfel_radius, auto_vertex_radius(mesh), 1e-9f);
  EXPECT_GT(in.surfel_radius, 0.f);
  EXPECT_LT(in.surfel_radius, 0.02f);  // a 10 cm mug: discs of a few mm
  LoadOptions area;
  area.surfels = "area";
  area.samples = 500;
  EXPECT_EQ(load_surfels("builtin:mug", area).cloud.size(), 500u);
  EXPECT_THROW(load_surfels("builtin:teapot"), InvalidInput);
}

TEST(LoadInput, PlyWithFacesIsAMeshAndWithoutFacesACloud) {
  test::TempDir dir;
  const TriMesh box = make_builtin_shape("box");
  write_mesh(box, dir / "box.ply");
  const LoadedInput mesh = load_surfels((dir / "box.ply").string());
  EXPECT_EQ(mesh.kind, "mesh");
  EXPECT_EQ(mesh.mesh_faces, box.num_faces());

  SurfelCloud cloud = load_surfels("builtin:sphere").cloud;
  write_cloud(cloud, dir / "sphere.ply.gz");
  const LoadedInput back = load_surfels((dir / "sphere.ply.gz").string());
  EXPECT_EQ(back.kind, "cloud");
  EXPECT_EQ(back.cloud.positions, cloud.positions);
  EXPECT_FALSE(back.normals_estimated);
}

TEST(LoadInput, CloudWithoutNormalsGetsEstimatedOutwardNormals) {
  test::TempDir dir;
  // A PCD with x y z only: points on a sphere of radius 0.1 m.
  const SurfelCloud sphere = test::sphere_cloud(2000, 0.1f, 0.005f);
  std::string pcd =
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2000\n"
      "HEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2000\nDATA ascii\n";
  for (std::size_t i = 0; i < sphere.size(); ++i) {
    const Eigen::Vector3f p = sphere.position(i);
    pcd += std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) + "\n";
  }
  test::write_text(dir / "bare.pcd", pcd);
  const LoadedInput in = load_surfels((dir / "bare.pcd").string());
  EXPECT_TRUE(in.normals_estimated);
  ASSERT_EQ(in.cloud.size(), 2000u);
  double worst = 1;
  for (std::size_t i = 0; i < in.cloud.size(); ++i)
    worst = std::min<double>(worst, in.cloud.normal(i).dot(in.cloud.position(i).normalized()));
  EXPECT_GT(worst, std::cos(10.0 * M_PI / 180.0));  // outward, within 10 degrees

  LoadOptions strict;
  strict.estimate_missing_normals = false;
  EXPECT_THROW(load_surfels((dir / "bare.pcd").string(), strict), InvalidInput);
}

TEST(LoadInput, UnknownFormatAndMissingFileAreClearErrors) {
  test::TempDir dir;
  test::write_text(dir / "x.stl", "solid x\n");
  try {
    load_surfels((dir / "x.stl").string());
    FAIL() << "accepted .stl";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("x.stl"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("expected .off"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_surfels((dir / "none.off").string()), ParseError);
}

}  // namespace
}  // namespace partgrasp
