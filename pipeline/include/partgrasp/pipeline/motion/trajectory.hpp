// Time parameterisation of a joint path, and trajectory files for a real controller.
//
// time_parameterize moves along the straight joint-space segments of a path (the segments the
// planner checked), stopping at every waypoint: each segment follows one trapezoidal velocity
// profile in its path parameter s ∈ [0, 1] (accelerate, cruise, decelerate; a triangle when the
// segment is too short to reach cruise speed), all joints synchronised, as fast as the joint
// velocity and acceleration limits allow, then slowed so that its duration is a whole number of
// sample periods. The result is sampled at that fixed period, so every waypoint is a sample.
//
// Units: seconds, rad, rad/s, rad/s².
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "partgrasp/pipeline/motion/robot_model.hpp"

namespace partgrasp {

struct JointLimits {
  std::vector<double> max_velocity;      // per joint, rad/s, finite and > 0
  std::vector<double> max_acceleration;  // per joint, rad/s², finite and > 0
};

// The model's per-joint limits, scaled (scales in (0, 1] slow the robot down, e.g. 0.5 for a
// first run on hardware). Throws InvalidInput for a scale outside (0, 1] or a joint whose limit
// is not > 0.
JointLimits joint_limits(const RobotModel& robot, double velocity_scale = 1.0,
                         double acceleration_scale = 1.0);

struct TimeParameterizationOptions {
  double sample_period = 0.008;  // s, > 0 (the UR controller's 125 Hz)
};

// A trajectory as samples: times[k], positions[k], velocities[k] (dof values each).
struct TimedTrajectory {
  std::vector<std::string> joint_names;  // empty, or dof names (no commas, quotes or spaces)
  std::vector<double> times;             // strictly increasing, times[0] = 0 when parameterised
  std::vector<std::vector<double>> positions;
  std::vector<std::vector<double>> velocities;
  // Times at which the trajectory is at the path's waypoints (from time_parameterize; written
  // to JSON, not to CSV).
  std::vector<double> waypoint_times;
  // The jaw aperture (m) the hand moves with, open, until it closes at the end (from
  // plan_grasp_motion; written to JSON, not to CSV). 0: the robot model's open hand.
  double gripper_opening = 0;

  std::size_t size() const { return times.size(); }
  int dof() const { return positions.empty() ? 0 : int(positions.front().size()); }
  double duration() const { return times.empty() ? 0.0 : times.back() - times.front(); }
};

// The trajectory through `waypoints` (see the file comment). Consecutive equal waypoints are
// one stop. joint_names are copied when given (empty or one per joint). Throws InvalidInput for
// no waypoints, waypoints of unequal size or with non-finite values, limits of the wrong size
// or not > 0, a sample period not > 0.
TimedTrajectory time_parameterize(std::span<const std::vector<double>> waypoints,
                                  const JointLimits& limits,
                                  const TimeParameterizationOptions& options = {},
                                  std::span<const std::string> joint_names = {});

struct TrajectoryPoint {
  std::vector<double> position;
  std::vector<double> velocity;
};

// The state at time t, clamped into [times.front(), times.back()]: a stored sample exactly at a
// sample time, cubic Hermite interpolation of the neighbouring samples' positions and velocities
// in between (continuous position and velocity; the limits are guaranteed at the samples, the
// interpolant may exceed the acceleration limit slightly between them). Throws InvalidInput for
// an empty trajectory or a non-finite t.
TrajectoryPoint sample(const TimedTrajectory& trajectory, double t);

// Checks sizes (positions and velocities one per time, dof values each, names empty or dof),
// finiteness, strictly increasing times, names without separators. Throws InvalidInput naming
// `what` and the first offending sample.
void validate(const TimedTrajectory& trajectory, std::string_view what = "trajectory");

// ---- Files for a trajectory-file executor ----
//
// JSON: {"format": "partgrasp-joint-trajectory", "version": 1, "joint_names": [...],
//        "times": [...], "positions": [[...], ...], "velocities": [[...], ...],
//        "waypoint_times": [...], "gripper_opening": m}  (the last two optional when reading)
// CSV:  comment lines start with '#'; a header "time,<name>.position...,<name>.velocity..."
//       (names j0, j1, ... when the trajectory has none); then one line per sample. Numbers are
//       written in the shortest form that reads back to the same double.
// Writers go through a temporary file renamed over `path` (engine/atomic_file.hpp) and validate
// first (InvalidInput). Readers throw ParseError naming the file and line (CSV) or field (JSON)
// for a missing file, bad syntax, a wrong format tag or version, a line with the wrong number
// of columns or a value that is not a finite number, and for content validate() rejects.
void write_trajectory_json(const TimedTrajectory& trajectory, const std::filesystem::path& path);
TimedTrajectory read_trajectory_json(const std::filesystem::path& path);
void write_trajectory_csv(const TimedTrajectory& trajectory, const std::filesystem::path& path);
TimedTrajectory read_trajectory_csv(const std::filesystem::path& path);
// The readers' parsers, on text in memory; `file` is the name errors carry.
TimedTrajectory parse_trajectory_json(std::string_view text, const std::string& file);
TimedTrajectory parse_trajectory_csv(std::string_view text, const std::string& file);

}  // namespace partgrasp
