#include "partgrasp/pipeline/scan/scan_simulator.hpp"

#include <cmath>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/ray_scene.hpp"
#include "partgrasp/pipeline/scan/scan_path.hpp"

namespace partgrasp {
namespace {

void check_world(const WorldMesh& world) {
  validate(world.mesh, "simulate_scan: world mesh");
  const std::size_t faces = world.mesh.num_faces();
  if (world.face_object.size() != faces)
    throw InvalidInput("simulate_scan: world: face_object has " +
                       std::to_string(world.face_object.size()) +
                       " entries, expected one per face (" + std::to_string(faces) + ")");
  if (world.face_part.size() != faces)
    throw InvalidInput("simulate_scan: world: face_part has " +
                       std::to_string(world.face_part.size()) +
                       " entries, expected one per face (" + std::to_string(faces) + ")");
}

void check_pose(const Eigen::Isometry3d& X, std::size_t i) {
  const Eigen::Matrix3d R = X.linear();
  const bool proper =
      X.matrix().allFinite() &&
      (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= 1e-6 &&
      std::abs(R.determinant() - 1.0) <= 1e-6;
  if (!proper)
    throw InvalidInput("simulate_scan: pose " + std::to_string(i) +
                       ": expected finite values and a proper rotation (orthonormal, det +1)");
}

}  // namespace

std::vector<DepthFrame> simulate_scan(const WorldMesh& world,
                                      std::span<const Eigen::Isometry3d> poses_WS,
                                      const DepthSensor& sensor) {
  validate(sensor);
  check_world(world);
  for (std::size_t i = 0; i < poses_WS.size(); ++i) check_pose(poses_WS[i], i);

  // Unit face normals once; the ray's incidence needs only |cos| so the winding does not matter.
  const TriMesh& mesh = world.mesh;
  std::vector<Eigen::Vector3f> normal_W(mesh.num_faces());
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    const auto& [a, b, c] = mesh.faces[f];
    const Eigen::Vector3f n =
        (mesh.vertices[std::size_t(b)] - mesh.vertices[std::size_t(a)])
            .cross(mesh.vertices[std::size_t(c)] - mesh.vertices[std::size_t(a)]);
    const float len = n.norm();
    normal_W[f] = len > 0 ? Eigen::Vector3f(n / len) : Eigen::Vector3f::Zero();
  }

  RayScene rays;
  rays.add_mesh(mesh);
  rays.commit();

  const int w = sensor.K.width, h = sensor.K.height;
  const std::size_t pixels = std::size_t(w) * std::size_t(h);
  std::vector<DepthFrame> frames(poses_WS.size());
  // Frames in parallel; render_depth and the per-row loop below nest inside (oneTBB balances).
  tbb::parallel_for(std::size_t(0), poses_WS.size(), [&](std::size_t i) {
    DepthFrame& frame = frames[i];
    frame.camera.K = sensor.K;
    frame.camera.X_WC = poses_WS[i].cast<float>();
    frame.depth.resize(pixels);
    frame.object.assign(pixels, -1);
    frame.part.assign(pixels, -1);
    std::vector<std::int32_t> primitive(pixels);
    rays.render_depth(frame.camera, frame.depth, primitive);
    const Eigen::Matrix3f R_WC = frame.camera.X_WC.linear();
    const std::uint64_t first_stream = std::uint64_t(i) * pixels;
    tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
      for (int r = rows.begin(); r != rows.end(); ++r) {
        for (int c = 0; c < w; ++c) {
          const std::size_t px = std::size_t(r) * w + c;
          const std::int32_t f = primitive[px];
          if (f < 0) {
            frame.depth[px] = 0.f;
            continue;
          }
          const Eigen::Vector3f d_W = R_WC * frame.camera.pixel_ray_C(r, c);
          const float cos_incidence = std::abs(d_W.dot(normal_W[std::size_t(f)])) / d_W.norm();
          const float z = sense_depth(sensor, frame.depth[px], cos_incidence, first_stream + px);
          frame.depth[px] = z;
          if (z > 0.f && world.face_object[std::size_t(f)] >= 0) {
            frame.object[px] = world.face_object[std::size_t(f)];
            frame.part[px] = world.face_part[std::size_t(f)];
          }
        }
      }
    });
  });
  return frames;
}

std::vector<Eigen::Isometry3d> scene_scan_poses(const Scene& scene) {
  return scene.scan_path ? scan_poses(*scene.scan_path) : default_scan_path(scene);
}

std::vector<DepthFrame> simulate_scene_scan(const Scene& scene,
                                            const std::filesystem::path& scene_dir,
                                            const DepthSensor& sensor, double completeness) {
  const std::vector<Eigen::Isometry3d> all = scene_scan_poses(scene);
  const std::vector<Eigen::Isometry3d> poses = truncate_path(all, completeness);
  const WorldMesh world = scene_world_mesh(scene, scene_dir, true);
  return simulate_scan(world, poses, sensor);
}

}  // namespace partgrasp
