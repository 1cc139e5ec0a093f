#include "partgrasp/pipeline/scan/scan_path.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <ostream>
#include <sstream>

#include "partgrasp/engine/atomic_file.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"

namespace partgrasp {
namespace {

[[noreturn]] void invalid(const std::string& what) {
  throw InvalidInput(what);
}

void check_finite(double v, const std::string& field) {
  if (!std::isfinite(v)) invalid(field + ": " + shortest_text(v) + ", expected a finite number");
}

void check_elevation(double el, const std::string& field) {
  if (!std::isfinite(el) || !(el > 0.0) || !(el <= 90.0))
    invalid(field + ": " + shortest_text(el) + " degrees, expected a finite number in (0, 90]");
}

bool proper_rotation(const Eigen::Matrix3d& R) {
  return ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= 1e-6) &&
         std::abs(R.determinant() - 1.0) <= 1e-6;
}

const char* const kFieldNames[8] = {"timestamp", "tx", "ty", "tz", "qx", "qy", "qz", "qw"};

}  // namespace

std::vector<StampedPose> parse_pose_text(std::string_view text, std::string_view source) {
  LineCursor cursor(text, std::string(source));
  std::vector<StampedPose> poses;
  std::string_view line;
  while (cursor.next_content(line, '#')) {
    Tokens tokens(line);
    std::array<double, 8> v{};
    std::string_view token;
    int n = 0;
    while (tokens.next(token)) {
      if (n < 8) {
        if (!parse_number(token, v[std::size_t(n)]))
          cursor.fail(std::string(kFieldNames[n]) + ": " + quote_token(token) +
                      ", expected a number");
        if (!std::isfinite(v[std::size_t(n)]))
          cursor.fail(std::string(kFieldNames[n]) + ": " + quote_token(token) +
                      ", expected a finite number");
      }
      ++n;
    }
    if (n != 8)
      cursor.fail(std::to_string(n) + " fields, expected 8: timestamp tx ty tz qx qy qz qw");
    const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);  // Eigen's order: w, x, y, z
    if (!(q.norm() >= 1e-9))
      cursor.fail("quaternion (qx qy qz qw) has zero length, expected a unit quaternion");
    if (!poses.empty() && !(v[0] > poses.back().timestamp))
      cursor.fail("timestamp " + shortest_text(v[0]) + " is not greater than the previous one (" +
                  shortest_text(poses.back().timestamp) + ")");
    StampedPose p;
    p.timestamp = v[0];
    p.X_WS.linear() = q.normalized().toRotationMatrix();
    p.X_WS.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    poses.push_back(p);
  }
  return poses;
}

std::vector<StampedPose> read_pose_file(const std::filesystem::path& path) {
  return parse_pose_text(read_file_bytes(path), path.string());
}

std::string pose_text(std::span<const StampedPose> poses) {
  std::ostringstream out;
  out << "# partgrasp scan path (TUM RGB-D trajectory format): world-from-sensor poses,\n"
         "# sensor frame x right, y down, z forward; metres, seconds\n"
         "# timestamp tx ty tz qx qy qz qw\n";
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const StampedPose& p = poses[i];
    const std::string where = "poses: pose " + std::to_string(i);
    check_finite(p.timestamp, where + ": timestamp");
    if (i > 0 && !(p.timestamp > poses[i - 1].timestamp))
      invalid(where + ": timestamp " + shortest_text(p.timestamp) +
              " is not greater than the previous one (" + shortest_text(poses[i - 1].timestamp) +
              ")");
    const Eigen::Vector3d t = p.X_WS.translation();
    const Eigen::Matrix3d R = p.X_WS.linear();
    if (!t.allFinite() || !R.allFinite()) invalid(where + ": the pose has a non-finite entry");
    if (!proper_rotation(R))
      invalid(where + ": the rotation is not proper (orthonormal with determinant +1)");
    Eigen::Quaterniond q(R);
    q.normalize();
    // q and -q are the same rotation; one sign makes files comparable line by line.
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    out << shortest_text(p.timestamp) << ' ' << shortest_text(t.x()) << ' ' << shortest_text(t.y())
        << ' ' << shortest_text(t.z()) << ' ' << shortest_text(q.x()) << ' ' << shortest_text(q.y())
        << ' ' << shortest_text(q.z()) << ' ' << shortest_text(q.w()) << '\n';
  }
  return out.str();
}

void write_pose_file(const std::filesystem::path& path, std::span<const StampedPose> poses) {
  const std::string text = pose_text(poses);  // validate before touching the file system
  write_file_atomically(path, text);
}

std::vector<StampedPose> stamp_poses(std::span<const Eigen::Isometry3d> poses_WS,
                                     double first_timestamp, double period) {
  check_finite(first_timestamp, "stamp_poses: first_timestamp");
  if (!std::isfinite(period) || !(period > 0))
    invalid("stamp_poses: period " + shortest_text(period) + " s, expected a finite number > 0");
  std::vector<StampedPose> out(poses_WS.size());
  for (std::size_t i = 0; i < poses_WS.size(); ++i) {
    out[i].timestamp = first_timestamp + double(i) * period;
    out[i].X_WS = poses_WS[i];
  }
  return out;
}

std::vector<Eigen::Isometry3d> arc_scan_path(const Eigen::Vector3d& centre, double distance,
                                             double elevation_deg, double start_deg, double end_deg,
                                             int count) {
  if (!centre.allFinite()) invalid("arc_scan_path: centre: expected 3 finite numbers");
  if (!std::isfinite(distance) || !(distance > 0))
    invalid("arc_scan_path: distance: " + shortest_text(distance) +
            " m, expected a finite number > 0");
  check_elevation(elevation_deg, "arc_scan_path: elevation_deg");
  check_finite(start_deg, "arc_scan_path: start_deg");
  check_finite(end_deg, "arc_scan_path: end_deg");
  if (count < 1 || count > 100000)
    invalid("arc_scan_path: count: " + std::to_string(count) + ", expected 1..100000");
  // The look-at geometry is scan_poses()'s: one definition of an arc pose in the code base.
  ScanPath path;
  path.kind = ScanPath::Kind::arc;
  const double el = elevation_deg * (std::numbers::pi / 180.0);
  path.arc.centre = centre;
  // cos(90°) is 6e-17, not 0: clamp so that a sensor right above stays right above.
  path.arc.radius = elevation_deg == 90.0 ? 0.0 : distance * std::cos(el);
  path.arc.height = distance * std::sin(el);
  path.arc.start_deg = start_deg;
  path.arc.end_deg = end_deg;
  path.arc.count = count;
  return scan_poses(path);
}

std::vector<Eigen::Isometry3d> hemisphere_scan_path(const HemispherePath& h) {
  if (h.elevations_deg.empty())
    invalid("hemisphere_scan_path: elevations_deg: empty, expected at least one ring");
  if (h.poses_per_ring < 1 || h.poses_per_ring > 100000)
    invalid("hemisphere_scan_path: poses_per_ring: " + std::to_string(h.poses_per_ring) +
            ", expected 1..100000");
  for (std::size_t k = 0; k < h.elevations_deg.size(); ++k)
    check_elevation(h.elevations_deg[k],
                    "hemisphere_scan_path: elevations_deg[" + std::to_string(k) + "]");
  std::vector<Eigen::Isometry3d> poses;
  poses.reserve(h.elevations_deg.size() * std::size_t(h.poses_per_ring));
  for (std::size_t k = 0; k < h.elevations_deg.size(); ++k) {
    const bool forward = k % 2 == 0;
    const auto ring =
        arc_scan_path(h.centre, h.distance, h.elevations_deg[k], forward ? h.start_deg : h.end_deg,
                      forward ? h.end_deg : h.start_deg, h.poses_per_ring);
    poses.insert(poses.end(), ring.begin(), ring.end());
  }
  return poses;
}

HemispherePath default_hemisphere_path(const Scene& scene) {
  HemispherePath h;
  h.centre = Eigen::Vector3d(0, 0, scene.table.height);
  // Far enough that objects at the table's edge stay beyond the sensor's 0.35 m minimum range.
  h.distance = std::max(0.9, 0.5 * scene.table.size.norm() + 0.4);
  return h;
}

std::vector<Eigen::Isometry3d> default_scan_path(const Scene& scene) {
  return hemisphere_scan_path(default_hemisphere_path(scene));
}

std::size_t truncated_count(std::size_t count, double completeness) {
  if (!(completeness > 0.0) || !(completeness <= 1.0))
    invalid("truncate_path: completeness " + shortest_text(completeness) +
            ", expected a number in (0, 1]");
  const double x = completeness * double(count);
  return std::min(count, std::size_t(std::ceil(x - 1e-9)));
}

std::vector<Eigen::Isometry3d> truncate_path(std::span<const Eigen::Isometry3d> poses,
                                             double completeness) {
  const std::size_t n = truncated_count(poses.size(), completeness);
  return {poses.begin(), poses.begin() + std::ptrdiff_t(n)};
}

std::vector<StampedPose> truncate_path(std::span<const StampedPose> poses, double completeness) {
  const std::size_t n = truncated_count(poses.size(), completeness);
  return {poses.begin(), poses.begin() + std::ptrdiff_t(n)};
}

std::vector<Eigen::Isometry3f> read_scan_poses(const std::filesystem::path& path,
                                               double completeness) {
  std::vector<Eigen::Isometry3f> poses;
  for (const StampedPose& sp : truncate_path(read_pose_file(path), completeness))
    poses.push_back(sp.X_WS.cast<float>());
  return poses;
}

}  // namespace partgrasp
