#include "partgrasp/engine/view_set.hpp"

#include <charconv>
#include <cmath>
#include <numbers>
#include <string>

#include "partgrasp/engine/error.hpp"

namespace partgrasp {

ViewFraming frame_cloud(const SurfelCloud& cloud, const Intrinsics& K, CentreMode mode) {
  if (cloud.empty()) throw InvalidInput("frame_cloud: the cloud is empty");
  ViewFraming f;
  if (mode == CentreMode::paper) {
    // paper.md §III-A/B: centroid, rho_proj = 1.2 rho_max 2 f_g / w_g.
    f.centre_W = centroid(cloud);
    float rho_max = 0.f;
    for (std::size_t i = 0; i < cloud.size(); ++i)
      rho_max = std::max(rho_max, (cloud.position(i) - f.centre_W).norm());
    f.distance = 1.2f * rho_max * 2.f * K.fx / float(K.width);
  } else {
    // ref: ViewGenerator — box centre, d = 1.1 R max(fx, fy) / (0.45 max(W, H)).
    const Aabb box = bounds(cloud);
    f.centre_W = box.centre();
    f.distance = 1.1f * box.half_diagonal() * std::max(K.fx, K.fy) /
                 (0.45f * float(std::max(K.width, K.height)));
  }
  if (!(f.distance > 0.f)) f.distance = 1.f;  // a single point: any distance frames it
  return f;
}

std::vector<Camera> reference_grid_views(const Intrinsics& K, const ViewFraming& framing,
                                         int step_y_deg, int step_z_deg) {
  if (step_y_deg <= 0 || step_y_deg > 180 || step_z_deg <= 0 || step_z_deg > 360)
    throw InvalidInput("reference grid: steps " + std::to_string(step_y_deg) + "," +
                       std::to_string(step_z_deg) + " deg, expected 0 < y <= 180, 0 < z <= 360");
  constexpr double kDeg = std::numbers::pi / 180.0;
  std::vector<Camera> views;
  for (int ty = 0; ty <= 180; ty += step_y_deg) {
    for (int tz = 0; tz <= 360 - step_z_deg; tz += step_z_deg) {
      // spec §1.4: R = Rz(tz) Ry(ty) Rx(0); C = c + R (0, 0, -d).
      const Eigen::Matrix3d R = (Eigen::AngleAxisd(tz * kDeg, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(ty * kDeg, Eigen::Vector3d::UnitY()))
                                    .toRotationMatrix();
      Camera cam;
      cam.K = K;
      cam.X_WC.linear() = R.cast<float>();
      cam.X_WC.translation() =
          framing.centre_W + (R * Eigen::Vector3d(0, 0, -framing.distance)).cast<float>();
      views.push_back(cam);
    }
  }
  return views;
}

std::vector<Camera> sphere_views(const Intrinsics& K, const ViewFraming& framing, int count) {
  if (count <= 0)
    throw InvalidInput("sphere views: count " + std::to_string(count) + ", expected > 0");
  std::vector<Camera> views;
  views.reserve(count);
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int k = 0; k < count; ++k) {
    // spec §1.4 uniform sphere (Fibonacci set).
    const double z = 1.0 - (2.0 * k + 1.0) / count;
    const double phi = k * golden;
    const double s = std::sqrt(std::max(0.0, 1.0 - z * z));
    const Eigen::Vector3d omega(s * std::cos(phi), s * std::sin(phi), z);
    const Eigen::Vector3d zc = -omega;
    Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
    if (std::fabs(up.dot(zc)) > 1.0 - 1e-6) up = Eigen::Vector3d::UnitX();
    const Eigen::Vector3d yc = -(up - up.dot(zc) * zc).normalized();
    const Eigen::Vector3d xc = yc.cross(zc);
    Camera cam;
    cam.K = K;
    cam.X_WC.linear().col(0) = xc.cast<float>();
    cam.X_WC.linear().col(1) = yc.cast<float>();
    cam.X_WC.linear().col(2) = zc.cast<float>();
    cam.X_WC.translation() = framing.centre_W + (framing.distance * omega).cast<float>();
    views.push_back(cam);
  }
  return views;
}

namespace {
int parse_int(std::string_view s, std::string_view spec) {
  int v = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || ptr != s.data() + s.size())
    throw InvalidInput("views '" + std::string(spec) + "': '" + std::string(s) +
                       "' is not an integer, expected grid, grid:STEP_Y,STEP_Z or sphere:K");
  return v;
}
}  // namespace

std::vector<Camera> make_views(std::string_view spec, const Intrinsics& K,
                               const ViewFraming& framing) {
  if (spec == "grid") return reference_grid_views(K, framing);
  if (spec.starts_with("grid:")) {
    const std::string_view rest = spec.substr(5);
    const auto comma = rest.find(',');
    if (comma == std::string_view::npos)
      throw InvalidInput("views '" + std::string(spec) + "': expected grid:STEP_Y,STEP_Z");
    return reference_grid_views(K, framing, parse_int(rest.substr(0, comma), spec),
                                parse_int(rest.substr(comma + 1), spec));
  }
  if (spec.starts_with("sphere:")) return sphere_views(K, framing, parse_int(spec.substr(7), spec));
  throw InvalidInput("views '" + std::string(spec) +
                     "': expected grid, grid:STEP_Y,STEP_Z or sphere:K");
}

}  // namespace partgrasp
