// Scan paths: the sensor poses X_WS (world from sensor) an eye-in-hand depth sensor passes
// through while the robot scans the table (paper.md §III, step 1), as pose files, generated
// rings, and truncated scans. Format and conventions: docs/scanning.md.
//
// Frames and units: metres, degrees in the generators' parameters; the world frame W is that of
// the scene (z up, table top at z = table.height); the sensor frame S is OpenCV's (x right,
// y down, z forward).
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "partgrasp/pipeline/synth/scene.hpp"

namespace partgrasp {

// One line of a TUM RGB-D trajectory file: a time and the sensor pose at that time.
struct StampedPose {
  double timestamp = 0.0;  // seconds (any origin)
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
};

// ---- Pose files (TUM RGB-D trajectory format) ----
//
// One pose per line, `timestamp tx ty tz qx qy qz qw`, fields separated by blanks; `#` starts a
// comment, blank lines are skipped. (tx, ty, tz) is the sensor position in W, (qx, qy, qz, qw)
// the unit quaternion of R_WS. Timestamps increase strictly from line to line.

// Parses pose-file text; `source` names it in errors. A quaternion that is not of unit length
// is normalised (files round their digits). Throws ParseError(source, line, ...) for a line
// with other than 8 fields, a field that is not a number, a non-finite number, a quaternion of
// (near) zero length (norm < 1e-9), or a timestamp not greater than the previous one.
std::vector<StampedPose> parse_pose_text(std::string_view text, std::string_view source = "poses");

// Reads a pose file (read_file_bytes: may be gzip-compressed). Errors as parse_pose_text with
// the path as source; ParseError "cannot open" for a missing file.
std::vector<StampedPose> read_pose_file(const std::filesystem::path& path);

// The poses as pose-file text: a comment header, then one line per pose with every number in
// the shortest form that reads back to the same double; quaternions are written with qw >= 0.
// Throws InvalidInput "poses: pose I: ..." for a non-finite timestamp or pose, a rotation that
// is not proper (orthonormal with det +1, within 1e-6), or a timestamp not greater than the one
// before it.
std::string pose_text(std::span<const StampedPose> poses);

// Writes pose_text(poses) atomically (a temporary beside `path`, then renamed). Errors as
// pose_text, Error when the file cannot be written.
void write_pose_file(const std::filesystem::path& path, std::span<const StampedPose> poses);

// Pose i stamped with first_timestamp + i * period (period > 0, finite; else InvalidInput).
std::vector<StampedPose> stamp_poses(std::span<const Eigen::Isometry3d> poses_WS,
                                     double first_timestamp = 0.0, double period = 1.0 / 30.0);

// ---- Generated paths ----

// `count` poses on a horizontal arc around `centre`, all at `distance` from it and at
// `elevation_deg` above the horizontal plane through it, looking at it: azimuths from start_deg
// to end_deg inclusive (a full 360° ring repeats its first pose at the end; use
// end = start + 360 (count - 1) / count to avoid that). A ScanArc with radius distance·cos(el)
// and height distance·sin(el), posed by scan_poses(): sensor x horizontal, y down in the image.
// Throws InvalidInput for a non-finite value, distance <= 0, elevation outside (0, 90], or count
// outside [1, 100000].
std::vector<Eigen::Isometry3d> arc_scan_path(const Eigen::Vector3d& centre, double distance,
                                             double elevation_deg, double start_deg, double end_deg,
                                             int count);

// Rings of a hemisphere around a centre, joined into one path a robot can follow without
// jumping back: ring k (elevations_deg[k]) runs from start_deg to end_deg when k is even and
// back from end_deg to start_deg when k is odd, each ring with poses_per_ring poses.
struct HemispherePath {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // the look-at point, W, m
  double distance = 0.7;                             // sensor to centre, m, > 0
  std::vector<double> elevations_deg{40.0, 55.0};    // each in (0, 90]; at least one
  double start_deg = -135.0;                         // azimuth range, degrees from +x to +y
  double end_deg = 135.0;
  int poses_per_ring = 16;  // >= 1
};
// Throws InvalidInput naming the field for the same rules as arc_scan_path.
std::vector<Eigen::Isometry3d> hemisphere_scan_path(const HemispherePath& path);

// The default scan of a scene: hemisphere_scan_path with the centre on the table top's centre
// (0, 0, table.height), distance max(0.9, half the table's diagonal + 0.4) m, two rings at 40°
// and 55° over azimuths -135°..135° (a three-quarter ring, the robot's base on the -x side),
// 16 poses each: 32 poses. With the default sensor (range 0.35-2 m, 60° x 47° field of view)
// every object on a default-sized table is in range and seen from all around.
HemispherePath default_hemisphere_path(const Scene& scene);
std::vector<Eigen::Isometry3d> default_scan_path(const Scene& scene);

// The first ceil(completeness * N) poses: the paper's partial scans (25, 50, 75, 100 %). A
// product within 1e-9 of an integer counts as that integer, so 0.3 * 10 gives 3, not 4. Throws
// InvalidInput for completeness outside (0, 1] or NaN.
std::size_t truncated_count(std::size_t count, double completeness);
std::vector<Eigen::Isometry3d> truncate_path(std::span<const Eigen::Isometry3d> poses,
                                             double completeness);
std::vector<StampedPose> truncate_path(std::span<const StampedPose> poses, double completeness);

// The scan path of a recorded cloud, for the viewpoint filter: the pose file's first
// truncated_count(N, completeness) poses X_WS, as floats. Throws what read_pose_file throws.
std::vector<Eigen::Isometry3f> read_scan_poses(const std::filesystem::path& path,
                                               double completeness = 1.0);

}  // namespace partgrasp
