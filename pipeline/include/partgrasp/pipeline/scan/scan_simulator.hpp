// The simulated scan: depth frames of a scene's meshes seen by a DepthSensor along a scan path
// (paper.md §III step 1, with the robot's eye-in-hand sensor replaced by ray casting).
#pragma once

#include <filesystem>
#include <span>
#include <vector>

#include <Eigen/Geometry>

#include "partgrasp/pipeline/scan/depth_frame.hpp"
#include "partgrasp/pipeline/scan/depth_sensor.hpp"
#include "partgrasp/pipeline/synth/scene.hpp"

namespace partgrasp {

// One DepthFrame per pose X_WS (world from sensor, OpenCV sensor frame), in order: camera
// {sensor.K, X_WS}, the sensor model applied to the ray-cast depth of `world.mesh` (the pixel
// ray's incidence angle taken from the hit face's geometric normal), and ground truth from
// world.face_object / face_part (object -1 for the table, nothing hit, or no return; part -1
// where object is -1). Frame i draws its noise from SplitMix64(sensor.seed, i * W * H + pixel),
// so the result is the same on any thread count, and a truncated path gives the first frames of
// the full one. Parallel over frames and pixels (oneTBB).
//
// Throws InvalidInput for an invalid sensor (validate), a mesh that fails validate(), face_object
// or face_part not of one entry per face, or a non-finite pose or improper rotation (pose I);
// Unavailable when Embree has no device.
std::vector<DepthFrame> simulate_scan(const WorldMesh& world,
                                      std::span<const Eigen::Isometry3d> poses_WS,
                                      const DepthSensor& sensor = {});

// The scan of a scene file's scene: scene_world_mesh(scene, scene_dir) with the table, along the
// scene's scan path when it has one (scan_poses) and default_scan_path(scene) otherwise,
// truncated to the first ceil(completeness * N) poses (truncate_path). Errors as the functions
// it calls.
std::vector<DepthFrame> simulate_scene_scan(const Scene& scene,
                                            const std::filesystem::path& scene_dir,
                                            const DepthSensor& sensor = {},
                                            double completeness = 1.0);

// The scan poses simulate_scene_scan uses (before truncation).
std::vector<Eigen::Isometry3d> scene_scan_poses(const Scene& scene);

}  // namespace partgrasp
