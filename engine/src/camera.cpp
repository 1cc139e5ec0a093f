#include "partgrasp/engine/camera.hpp"

#include <cmath>

#include "partgrasp/engine/error.hpp"

namespace partgrasp {

Intrinsics Intrinsics::square(int w) {
  Intrinsics K;
  K.width = K.height = w;
  K.fx = K.fy = float(w);
  K.cx = K.cy = float(w / 2);
  return K;
}

Eigen::Vector3f Camera::project(const Eigen::Vector3f& p_W) const {
  const Eigen::Vector3f p_C = X_CW() * p_W;
  return {K.fx * p_C.x() / p_C.z() + K.cx, K.fy * p_C.y() / p_C.z() + K.cy, p_C.z()};
}

Camera look_at(const Intrinsics& K, const Eigen::Vector3f& eye_W, const Eigen::Vector3f& target_W,
               const Eigen::Vector3f& up_W) {
  const Eigen::Vector3f forward = target_W - eye_W;
  if (!(forward.norm() > 0.f)) throw InvalidInput("look_at: eye and target coincide");
  const Eigen::Vector3f z = forward.normalized();
  const Eigen::Vector3f up_perp = up_W - up_W.dot(z) * z;
  if (!(up_perp.norm() > 1e-6f * up_W.norm()))
    throw InvalidInput("look_at: the up vector is parallel to the viewing direction");
  const Eigen::Vector3f y = -up_perp.normalized();  // image y points down: world up is -y
  const Eigen::Vector3f x = y.cross(z);
  Camera cam;
  cam.K = K;
  cam.X_WC.linear() << x, y, z;
  cam.X_WC.translation() = eye_W;
  return cam;
}

}  // namespace partgrasp
