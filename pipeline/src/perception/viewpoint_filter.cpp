// The viewpoint-aware filter (paper.md §III-B); the geometry and the decisions are in the header.
#include "partgrasp/pipeline/perception/viewpoint_filter.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/stopwatch.hpp"

namespace partgrasp {
namespace {

std::string fmt(const Eigen::Vector3f& v) {
  return "(" + std::to_string(v.x()) + ", " + std::to_string(v.y()) + ", " + std::to_string(v.z()) +
         ")";
}

void check_options(const ViewpointFilterOptions& o) {
  const auto angle_ok = [](double a) { return std::isfinite(a) && a > 0 && a <= std::numbers::pi; };
  if (!angle_ok(o.alpha_max))
    throw InvalidInput("filter_viewpoints: options.alpha_max " + std::to_string(o.alpha_max) +
                       " rad, expected in (0, pi]");
  if (!angle_ok(o.beta_max))
    throw InvalidInput("filter_viewpoints: options.beta_max " + std::to_string(o.beta_max) +
                       " rad, expected in (0, pi]");
  if (!std::isfinite(o.r_min) || o.r_min < 0 || std::isnan(o.r_max) || !(o.r_max > o.r_min))
    throw InvalidInput("filter_viewpoints: options.r_min " + std::to_string(o.r_min) +
                       " m, r_max " + std::to_string(o.r_max) +
                       " m, expected 0 <= r_min < r_max (r_min finite)");
  if (!std::isfinite(o.occlusion_epsilon) || o.occlusion_epsilon < 0.f)
    throw InvalidInput("filter_viewpoints: options.occlusion_epsilon " +
                       std::to_string(o.occlusion_epsilon) + " m, expected a finite number >= 0");
}

void check_sphere(const ObjectSphere& s) {
  if (!s.centre_W.allFinite())
    throw InvalidInput("filter_viewpoints: sphere centre " + fmt(s.centre_W) +
                       ", expected finite coordinates");
  if (!std::isfinite(s.rho_max) || !(s.rho_max > 0.f))
    throw InvalidInput("filter_viewpoints: rho_max " + std::to_string(s.rho_max) +
                       " m, expected a finite number > 0");
  if (!std::isfinite(s.shell) || s.shell < 0.f)
    throw InvalidInput("filter_viewpoints: shell " + std::to_string(s.shell) +
                       " m, expected a finite number >= 0");
}

void check_pose(const Eigen::Isometry3f& X_WS, std::size_t i) {
  const std::string what = "filter_viewpoints: scan pose " + std::to_string(i);
  if (!X_WS.matrix().allFinite()) throw InvalidInput(what + ": not finite, expected a rigid pose");
  const Eigen::Matrix3d R = X_WS.linear().cast<double>();
  const double off = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const double det = R.determinant();
  if (off > 1e-3 || std::fabs(det - 1.0) > 1e-3)
    throw InvalidInput(what + ": rotation has |R^T R - I| = " + std::to_string(off) + " and det " +
                       std::to_string(det) +
                       ", expected an orthonormal rotation (within 1e-3, det +1)");
}

}  // namespace

std::string_view to_string(ViewRejection reason) {
  switch (reason) {
    case ViewRejection::accepted:
      return "accepted";
    case ViewRejection::no_scan_poses:
      return "no scan poses";
    case ViewRejection::field_of_view:
      return "field of view (1)";
    case ViewRejection::orientation:
      return "orientation (2)";
    case ViewRejection::range:
      return "range (3)";
    case ViewRejection::occluded:
      return "occluded (4)";
  }
  return "unknown";
}

int ViewpointFilterResult::compatible_pose_count(int k) const {
  if (k < 0 || pose_count == 0 || std::size_t(k + 1) * std::size_t(pose_count) > stage.size())
    return 0;
  const auto first = stage.begin() + std::ptrdiff_t(k) * pose_count;
  return int(std::count(first, first + pose_count, std::uint8_t{4}));
}

std::vector<int> ViewpointFilterResult::recognition_views() const {
  if (!accepted.empty()) return accepted;
  std::vector<int> all(reason.size());
  for (int k = 0; k < int(all.size()); ++k) all[k] = k;
  return all;
}

ObjectSphere object_sphere(const SurfelCloud& object, float radius_scale) {
  if (object.empty()) throw InvalidInput("object_sphere: the object cloud is empty");
  validate(object, "object_sphere: object");
  if (!std::isfinite(radius_scale) || !(radius_scale > 0.f))
    throw InvalidInput("object_sphere: radius_scale " + std::to_string(radius_scale) +
                       ", expected a finite number > 0");
  ObjectSphere s;
  s.centre_W = centroid(object);
  float largest_radius = 0.f;
  for (std::size_t j = 0; j < object.size(); ++j) {
    s.rho_max = std::max(s.rho_max, (object.position(j) - s.centre_W).norm());
    largest_radius = std::max(largest_radius, object.radii[j]);
  }
  // A single surfel (or coincident ones) has no extent; its disc still does.
  if (!(s.rho_max > 0.f)) s.rho_max = largest_radius;
  s.shell = largest_radius * radius_scale;
  return s;
}

ViewpointFilterResult filter_viewpoints(std::span<const Camera> virtual_views,
                                        const ObjectSphere& sphere,
                                        std::span<const Eigen::Isometry3f> scan_poses_WS,
                                        const RayScene* occluders,
                                        const ViewpointFilterOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  check_options(options);
  check_sphere(sphere);
  if (occluders != nullptr && !occluders->committed())
    throw Error("filter_viewpoints: the occluder scene is not committed, call commit() first");

  const std::size_t K = virtual_views.size();
  const std::size_t I = scan_poses_WS.size();

  // Per view: O_Ak on the bounding sphere and the unit principal axis z_Ak (double: the cosines
  // are compared with thresholds, and 1440 pairs cost nothing).
  const Eigen::Vector3d c = sphere.centre_W.cast<double>();
  const double rho = sphere.rho_max;
  std::vector<Eigen::Vector3d> O_A(K), z_A(K);
  for (std::size_t k = 0; k < K; ++k) {
    const Camera& cam = virtual_views[k];
    const Eigen::Vector3d axis = cam.axis_W().cast<double>();
    if (!cam.X_WC.matrix().allFinite() || std::fabs(axis.norm() - 1.0) > 1e-3)
      throw InvalidInput("filter_viewpoints: virtual view " + std::to_string(k) +
                         ": principal axis " + fmt(cam.axis_W()) +
                         ", expected a finite unit vector (a rigid camera pose)");
    z_A[k] = axis.normalized();
    O_A[k] = c - rho * z_A[k];  // same azimuth and elevation as A_k: w_k = -z_Ak
  }
  std::vector<Eigen::Vector3d> O_P(I), z_P(I);
  for (std::size_t i = 0; i < I; ++i) {
    check_pose(scan_poses_WS[i], i);
    O_P[i] = scan_poses_WS[i].translation().cast<double>();
    z_P[i] = scan_poses_WS[i].linear().col(2).cast<double>().normalized();
  }

  // angle < max  <=>  cos(angle) > cos(max), since acos is strictly decreasing on [-1, 1].
  const double cos_alpha_max = std::cos(options.alpha_max);
  const double cos_beta_max = std::cos(options.beta_max);

  ViewpointFilterResult result;
  result.pose_count = int(I);
  result.stage.assign(K * I, 0);
  std::vector<Segment> segments;
  std::vector<std::size_t> segment_pair;  // segments[q] tests pair segment_pair[q] = k * I + i
  for (std::size_t k = 0; k < K; ++k) {
    for (std::size_t i = 0; i < I; ++i) {
      const Eigen::Vector3d o = O_A[k] - O_P[i];  // sensor centre -> O_Ak
      const double length = o.norm();
      std::uint8_t stage = 0;
      if (length > 0 && o.dot(z_P[i]) > cos_alpha_max * length) {
        stage = 1;
        const double cos_beta = o.dot(z_A[k]) / length;
        if (cos_beta > cos_beta_max) {
          stage = 2;
          if (options.r_min < length && length < options.r_max) {
            stage = 3;
            // Stop where the ray towards O_Ak enters the ball of radius rho + shell: the positive
            // root s of |O_Ak - s u - c|^2 = (rho + shell)^2, i.e.
            // s^2 + 2 rho cos_beta s - (2 rho shell + shell^2) = 0 (u = o / |o|, z_Ak = -w_k).
            const double shell = sphere.shell;
            const double s = -rho * cos_beta + std::sqrt(rho * rho * cos_beta * cos_beta +
                                                         2 * rho * shell + shell * shell);
            if (occluders == nullptr || !(s < length)) {
              stage = 4;  // nothing to test: no scene, or the sensor is inside the ball
            } else {
              const Eigen::Vector3d end = O_A[k] - (s / length) * o;
              segments.push_back({O_P[i].cast<float>(), end.cast<float>()});
              segment_pair.push_back(k * I + i);
            }
          }
        }
      }
      result.stage[k * I + i] = stage;
    }
  }

  if (!segments.empty()) {
    std::vector<std::uint8_t> blocked(segments.size());
    occluders->occluded(segments, blocked, options.occlusion_epsilon);
    for (std::size_t q = 0; q < segments.size(); ++q)
      if (!blocked[q]) result.stage[segment_pair[q]] = 4;
  }
  result.occlusion_queries = int(segments.size());

  result.reason.assign(K, ViewRejection::accepted);
  for (std::size_t k = 0; k < K; ++k) {
    std::uint8_t best = 0;
    for (std::size_t i = 0; i < I; ++i) best = std::max(best, result.stage[k * I + i]);
    if (best == 4) {
      result.accepted.push_back(int(k));
      continue;
    }
    result.rejected.push_back(int(k));
    result.reason[k] = I == 0      ? ViewRejection::no_scan_poses
                       : best == 0 ? ViewRejection::field_of_view
                       : best == 1 ? ViewRejection::orientation
                       : best == 2 ? ViewRejection::range
                                   : ViewRejection::occluded;
  }
  result.seconds = seconds_since(start);
  return result;
}

RayScene make_occluder_scene(const SurfelCloud& scene_map, std::span<const int> exclude,
                             float radius_scale) {
  RayScene scene;
  if (exclude.empty()) {
    scene.add_surfels(scene_map, radius_scale);
  } else {
    std::vector<std::uint8_t> keep(scene_map.size(), 1);
    for (std::size_t e = 0; e < exclude.size(); ++e) {
      const int j = exclude[e];
      if (j < 0 || std::size_t(j) >= scene_map.size())
        throw InvalidInput("make_occluder_scene: exclude[" + std::to_string(e) +
                           "] = " + std::to_string(j) + ", expected a surfel index in [0, " +
                           std::to_string(scene_map.size()) + ")");
      keep[std::size_t(j)] = 0;
    }
    scene.add_surfels(select_surfels(scene_map, keep), radius_scale);
  }
  scene.commit();
  return scene;
}

}  // namespace partgrasp
