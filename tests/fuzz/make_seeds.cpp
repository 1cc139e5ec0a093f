// Writes the seed corpora of the fuzz targets (scripts/fuzz.sh runs it; nothing is committed):
// small meshes and clouds in every format and encoding the writers produce, gzip-wrapped
// copies, and LZF blocks, each a valid input the fuzzer then mutates.
//   make_seeds OUT_DIR   ->  OUT_DIR/<target>/<name>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "partgrasp/engine/cloud_io.hpp"
#include "partgrasp/engine/depth_png.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/mesh_io.hpp"
#include "partgrasp/kernels/label_transfer.hpp"
#include "partgrasp/kernels/slabs.hpp"
#include "partgrasp/pipeline/motion/trajectory.hpp"
#include "partgrasp/pipeline/motion/urdf_robot.hpp"
#include "partgrasp/pipeline/recognition/part_dataset.hpp"
#include "partgrasp/pipeline/scan/scan_path.hpp"
#include "partgrasp/pipeline/synth/object_families.hpp"
#include "partgrasp/pipeline/synth/scene.hpp"

namespace fs = std::filesystem;
using namespace partgrasp;

namespace {

// A labelled, coloured square pyramid: 5 vertices, 6 triangles, 2 parts.
TriMesh pyramid() {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5f, 0.5f, 0.8f}};
  m.faces = {{0, 2, 1}, {0, 3, 2}, {0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};
  m.label_set.add("base");
  m.label_set.add("side");
  m.face_labels = {0, 0, 1, 1, 1, 1};
  m.vertex_labels = {0, 0, 0, 0, 1};
  m.vertex_colors = {255, 0, 0, 0, 255, 0, 0, 0, 255, 9, 9, 9, 200, 100, 50};
  return m;
}

// Twelve labelled, coloured surfels.
SurfelCloud cloud() {
  SurfelCloud c;
  c.label_set.add("a");
  c.label_set.add("b");
  for (int i = 0; i < 12; ++i)
    c.push_back({0.01f * i, 0.02f * (i % 3), 0.5f}, {0, 0, 1}, 0.004f + 0.0001f * i);
  for (int i = 0; i < 12; ++i) {
    c.labels.push_back(i % 2);
    for (int k = 0; k < 3; ++k) c.colors.push_back(std::uint8_t(20 * i + 7 * k));
  }
  return c;
}

// A one-category dataset of two 16 x 16 images: a square with a notch (labels 0 and 1) and a
// ring, so the seeds hold slabs with holes and more than one label run per row.
PartDataset tiny_dataset() {
  PartDataset ds;
  ds.params = bish_pa_params("P1");
  ds.params.image_size = 16;
  ds.categories.push_back({"cup", {"body", "handle"}, {0}, {0}});
  ds.clouds.push_back({"cup_0", 0, 0, 2});
  const int n = ds.params.image_size;
  for (int view = 0; view < 2; ++view) {
    std::vector<std::uint8_t> mask(n * n, 0);
    std::vector<std::int16_t> labels(n * n, 0);
    for (int r = 3; r < 13; ++r)
      for (int c = 3; c < 13; ++c) {
        const bool inside =
            view == 0 ? !(r > 6 && r < 9 && c > 9) : (r < 6 || r > 9 || c < 6 || c > 9);
        mask[r * n + c] = inside;
        labels[r * n + c] = inside && c > 8 ? 1 : 0;
      }
    DatasetImage im;
    im.cloud = 0;
    im.view = view;
    im.slabs = make_slab_image(MaskView{n, n, mask.data(), n}, ds.params.dataset_slabs, false);
    im.labels = make_label_run_image(labels, n, n);
    ds.images.push_back(std::move(im));
  }
  return ds;
}

// A scene of two family objects and an arc scan path.
Scene tiny_scene() {
  Scene scene;
  SceneObject mug;
  mug.name = "cup_a";
  mug.category = mug.family = "cup";
  mug.seed = 3;
  mug.parts = {"body", "handle"};
  mug.X_WO.translation() = Eigen::Vector3d(0.1, -0.05, 0);
  SceneObject hammer = mug;
  hammer.name = "hammer_b";
  hammer.category = hammer.family = "hammer";
  hammer.parts = synth_parts("hammer");
  hammer.X_WO.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  scene.objects = {mug, hammer};
  scene.scan_path = ScanPath{ScanPath::Kind::arc, {}, ScanArc{}};
  scene.seed = 11;
  return scene;
}

void copy_into(const fs::path& from, const fs::path& dir) {
  fs::create_directories(dir);
  fs::copy_file(from, dir / from.filename(), fs::copy_options::overwrite_existing);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 2;
  }
  const fs::path out = argv[1];
  const fs::path work = out / "_written";
  try {
    fs::create_directories(work);
    const TriMesh mesh = pyramid();
    write_mesh(mesh, work / "pyramid.off");
    write_mesh(mesh, work / "pyramid.obj");
    write_mesh(mesh, work / "pyramid_ascii.ply", {.ply_encoding = PlyEncoding::ascii});
    write_mesh(mesh, work / "pyramid_le.ply", {.ply_encoding = PlyEncoding::binary_little_endian});
    write_mesh(mesh, work / "pyramid_be.ply", {.ply_encoding = PlyEncoding::binary_big_endian});
    write_mesh(mesh, work / "pyramid.off.gz");
    copy_into(work / "pyramid.off", out / "mesh_off");
    copy_into(work / "pyramid.obj", out / "mesh_obj");
    for (const char* f : {"pyramid_ascii.ply", "pyramid_le.ply", "pyramid_be.ply"})
      copy_into(work / f, out / "mesh_ply");
    copy_into(work / "pyramid.off.gz", out / "gzip");

    const SurfelCloud c = cloud();
    write_cloud(c, work / "cloud_ascii.pcd", {.encoding = CloudEncoding::ascii});
    write_cloud(c, work / "cloud_binary.pcd", {.encoding = CloudEncoding::binary});
    write_cloud(c, work / "cloud_compressed.pcd", {.encoding = CloudEncoding::binary_compressed});
    write_cloud(c, work / "cloud_ascii.ply", {.encoding = CloudEncoding::ascii});
    write_cloud(c, work / "cloud_le.ply", {.encoding = CloudEncoding::binary});
    write_cloud(c, work / "cloud_be.ply", {.encoding = CloudEncoding::binary_big_endian});
    for (const char* f : {"cloud_ascii.pcd", "cloud_binary.pcd", "cloud_compressed.pcd"})
      copy_into(work / f, out / "cloud_pcd");
    for (const char* f : {"cloud_ascii.ply", "cloud_le.ply", "cloud_be.ply"})
      copy_into(work / f, out / "cloud_ply");

    // LZF: 4 bytes of expected size, then the block.
    fs::create_directories(out / "lzf");
    const std::string plain = "partgrasp partgrasp partgrasp surfels surfels 0123456789 0123456789";
    const std::string packed = lzf_compress(plain);
    std::uint32_t n = std::uint32_t(plain.size());
    std::string seed(4, '\0');
    std::memcpy(seed.data(), &n, 4);
    std::ofstream(out / "lzf" / "text.lzf", std::ios::binary) << seed + packed;

    // PSB labels: a valid .seg for the harness's 6-face pyramid, and a .vseg for its 5 vertices
    // (the harness sends inputs of length 3 mod 4 to the .vseg file).
    fs::create_directories(out / "psb_labels");
    std::ofstream(out / "psb_labels" / "pyramid.seg", std::ios::binary) << "0\n0\n1\n1\n1\n1\n";
    std::ofstream(out / "psb_labels" / "pyramid.vseg", std::ios::binary) << "0 0 0 0 1\n -1\n";

    // A 16-bit depth PNG, 8 x 6 px, and a trajectory of 2 joints and 3 samples in JSON and CSV.
    DepthImage16 depth;
    depth.width = 8;
    depth.height = 6;
    for (int i = 0; i < 48; ++i) depth.values.push_back(std::uint16_t(i == 5 ? 0 : 1000 + 37 * i));
    write_depth_png(work / "depth.png", depth);
    copy_into(work / "depth.png", out / "depth_png");
    TimedTrajectory t;
    t.joint_names = {"shoulder", "elbow"};
    t.times = {0, 0.008, 0.016};
    t.positions = {{0, 0}, {0.001, -0.002}, {0.004, -0.008}};
    t.velocities = {{0, 0}, {0.25, -0.5}, {0, 0}};
    t.waypoint_times = {0, 0.016};
    t.gripper_opening = 0.0425;
    write_trajectory_json(t, work / "trajectory.json");
    write_trajectory_csv(t, work / "trajectory.csv");
    copy_into(work / "trajectory.json", out / "trajectory_json");
    copy_into(work / "trajectory.csv", out / "trajectory_csv");

    // Scene, pose file, part dataset, URDF.
    fs::create_directories(out / "scene_json");
    std::ofstream(out / "scene_json" / "two_objects.json", std::ios::binary)
        << scene_to_json(tiny_scene());
    std::vector<StampedPose> poses(3);
    for (int i = 0; i < 3; ++i) {
      poses[i].timestamp = 0.033 * i;
      poses[i].X_WS.translation() = Eigen::Vector3d(0.5, 0.1 * i, 0.4);
      poses[i].X_WS.linear() =
          Eigen::AngleAxisd(0.3 * i, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    }
    write_pose_file(work / "poses.txt", poses);
    copy_into(work / "poses.txt", out / "pose_text");
    save_part_dataset(tiny_dataset(), work / "tiny.pgds");
    copy_into(work / "tiny.pgds", out / "part_dataset");
    fs::create_directories(out / "urdf");
    std::ofstream(out / "urdf" / "ur5.urdf", std::ios::binary) << builtin_robot_urdf("ur5");
    // Each seed is valid: the readers accept it (a seed that fails early would only teach the
    // fuzzer the first check).
    read_scene_file(out / "scene_json" / "two_objects.json");
    read_pose_file(out / "pose_text" / "poses.txt");
    load_part_dataset(out / "part_dataset" / "tiny.pgds");
    load_robot_urdf(out / "urdf" / "ur5.urdf");
    fs::remove_all(work);
  } catch (const Error& e) {
    std::fprintf(stderr, "make_seeds: %s\n", e.what());
    return 1;
  }
  return 0;
}
