// Pinhole camera in the OpenCV convention: x right, y down, z forward (the principal axis).
//
// A camera-frame point p_C = (x, y, z), z > 0, falls on the continuous image position
// u = fx x / z + cx (columns), v = fy y / z + cy (rows); pixel (row r, column c) covers
// [c, c+1) x [r, r+1), so its centre is (c + 0.5, r + 0.5) — spec §1.4.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace partgrasp {

struct Intrinsics {
  int width = 256;               // pixels
  int height = 256;              // pixels
  float fx = 256.f, fy = 256.f;  // pixels
  float cx = 128.f, cy = 128.f;  // pixels

  // The reference's intrinsics for a square W x W image: f = W, c = floor(W / 2) (spec §1.3).
  static Intrinsics square(int w);
};

struct Camera {
  Intrinsics K;
  Eigen::Isometry3f X_WC = Eigen::Isometry3f::Identity();  // world from camera

  Eigen::Vector3f centre_W() const { return X_WC.translation(); }
  // The principal axis (camera +z) in the world frame.
  Eigen::Vector3f axis_W() const { return X_WC.linear().col(2); }
  Eigen::Isometry3f X_CW() const { return X_WC.inverse(Eigen::Isometry); }

  // Continuous image position (u, v) and depth z of a world point; z <= 0 means behind.
  Eigen::Vector3f project(const Eigen::Vector3f& p_W) const;
  // The camera-frame ray direction through the centre of pixel (row, col), with z = 1.
  Eigen::Vector3f pixel_ray_C(int row, int col) const {
    return {(col + 0.5f - K.cx) / K.fx, (row + 0.5f - K.cy) / K.fy, 1.f};
  }
};

// A camera at `eye_W` looking at `target_W`, with world `up_W` shown upward in the image
// (camera -y). Throws InvalidInput when eye == target or up is parallel to the view axis.
Camera look_at(const Intrinsics& K, const Eigen::Vector3f& eye_W, const Eigen::Vector3f& target_W,
               const Eigen::Vector3f& up_W = Eigen::Vector3f::UnitZ());

}  // namespace partgrasp
