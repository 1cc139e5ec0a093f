// Trapezoidal time parameterisation and trajectory files. See trajectory.hpp.
#include "partgrasp/pipeline/motion/trajectory.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <ostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "partgrasp/engine/atomic_file.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"

namespace partgrasp {

namespace {

constexpr const char* kJsonFormat = "partgrasp-joint-trajectory";
constexpr int kJsonVersion = 1;

// The path parameter s(τ) ∈ [0, 1] of one segment at the fastest synchronised trapezoid: s'
// at most `max_rate`, |s''| at most `max_accel` (both already divided by the joint travel).
struct SegmentProfile {
  double accel = 0;      // |s''| while accelerating and braking
  double peak_rate = 0;  // s' while cruising (or at the apex of a triangle)
  double ramp_time = 0;  // accelerating, and again braking
  double cruise_time = 0;
  double duration() const { return 2 * ramp_time + cruise_time; }

  static SegmentProfile fastest(double max_rate, double max_accel) {
    SegmentProfile p;
    p.accel = max_accel;
    if (max_rate * max_rate / max_accel >= 1.0) {
      // Reaching max_rate and braking again would cover more than the whole segment: triangle.
      p.ramp_time = std::sqrt(1.0 / max_accel);
      p.peak_rate = max_accel * p.ramp_time;
    } else {
      p.ramp_time = max_rate / max_accel;
      p.peak_rate = max_rate;
      p.cruise_time = 1.0 / max_rate - p.ramp_time;
    }
    return p;
  }

  // s and s' at τ ∈ [0, duration()].
  void evaluate(double tau, double& s, double& rate) const {
    const double T = duration();
    if (tau <= ramp_time) {
      s = 0.5 * accel * tau * tau;
      rate = accel * tau;
    } else if (tau <= ramp_time + cruise_time) {
      s = 0.5 * accel * ramp_time * ramp_time + peak_rate * (tau - ramp_time);
      rate = peak_rate;
    } else {
      const double left = std::max(0.0, T - tau);
      s = 1.0 - 0.5 * accel * left * left;
      rate = accel * left;
    }
  }
};

void check_limits(const JointLimits& limits, std::size_t dof) {
  if (limits.max_velocity.size() != dof || limits.max_acceleration.size() != dof)
    throw InvalidInput("time_parameterize: limits for " +
                       std::to_string(limits.max_velocity.size()) + " / " +
                       std::to_string(limits.max_acceleration.size()) +
                       " joints (velocity / acceleration), expected " + std::to_string(dof));
  for (std::size_t j = 0; j < dof; ++j) {
    const double v = limits.max_velocity[j], a = limits.max_acceleration[j];
    if (!std::isfinite(v) || v <= 0)
      throw InvalidInput("time_parameterize: joint " + std::to_string(j) + " max_velocity " +
                         shortest_text(v) + " rad/s, expected finite and > 0");
    if (!std::isfinite(a) || a <= 0)
      throw InvalidInput("time_parameterize: joint " + std::to_string(j) + " max_acceleration " +
                         shortest_text(a) + " rad/s², expected finite and > 0");
  }
}

bool good_name(std::string_view name) {
  if (name.empty()) return false;
  for (const char c : name)
    if (c == ',' || c == '"' || c == '\\' || c == '#' ||
        std::isspace(static_cast<unsigned char>(c)) || static_cast<unsigned char>(c) < 0x20)
      return false;
  return true;
}

std::string csv_name(const TimedTrajectory& t, int j) {
  return t.joint_names.empty() ? "j" + std::to_string(j) : t.joint_names[j];
}

}  // namespace

JointLimits joint_limits(const RobotModel& robot, double velocity_scale,
                         double acceleration_scale) {
  if (!(velocity_scale > 0 && velocity_scale <= 1))
    throw InvalidInput("joint_limits: velocity_scale " + shortest_text(velocity_scale) +
                       ", expected (0, 1]");
  if (!(acceleration_scale > 0 && acceleration_scale <= 1))
    throw InvalidInput("joint_limits: acceleration_scale " + shortest_text(acceleration_scale) +
                       ", expected (0, 1]");
  JointLimits limits;
  for (const RobotJoint& j : robot.joints) {
    if (!(j.max_velocity > 0) || !(j.max_acceleration > 0) || !std::isfinite(j.max_velocity) ||
        !std::isfinite(j.max_acceleration))
      throw InvalidInput("joint_limits: robot '" + robot.name + "' joint '" + j.name +
                         "': velocity " + shortest_text(j.max_velocity) + " rad/s, acceleration " +
                         shortest_text(j.max_acceleration) + " rad/s², expected finite and > 0");
    limits.max_velocity.push_back(velocity_scale * j.max_velocity);
    limits.max_acceleration.push_back(acceleration_scale * j.max_acceleration);
  }
  return limits;
}

TimedTrajectory time_parameterize(std::span<const std::vector<double>> waypoints,
                                  const JointLimits& limits,
                                  const TimeParameterizationOptions& options,
                                  std::span<const std::string> joint_names) {
  if (waypoints.empty())
    throw InvalidInput("time_parameterize: no waypoints, expected at least one");
  const std::size_t dof = waypoints.front().size();
  if (dof == 0) throw InvalidInput("time_parameterize: waypoints have no joint values");
  for (std::size_t w = 0; w < waypoints.size(); ++w) {
    if (waypoints[w].size() != dof)
      throw InvalidInput("time_parameterize: waypoint " + std::to_string(w) + " has " +
                         std::to_string(waypoints[w].size()) + " values, expected " +
                         std::to_string(dof));
    for (std::size_t j = 0; j < dof; ++j)
      if (!std::isfinite(waypoints[w][j]))
        throw InvalidInput("time_parameterize: waypoint " + std::to_string(w) + " joint " +
                           std::to_string(j) + " is not finite");
  }
  check_limits(limits, dof);
  const double dt = options.sample_period;
  if (!std::isfinite(dt) || dt <= 0)
    throw InvalidInput("time_parameterize: sample_period " + shortest_text(dt) +
                       " s, expected > 0");
  if (!joint_names.empty() && joint_names.size() != dof)
    throw InvalidInput("time_parameterize: " + std::to_string(joint_names.size()) +
                       " joint names, expected " + std::to_string(dof) + " or none");

  TimedTrajectory out;
  out.joint_names.assign(joint_names.begin(), joint_names.end());
  const auto push = [&](std::size_t index, std::vector<double> q, std::vector<double> v) {
    out.times.push_back(double(index) * dt);  // from the index: no drift over long paths
    out.positions.push_back(std::move(q));
    out.velocities.push_back(std::move(v));
  };
  std::size_t index = 0;
  push(0, waypoints.front(), std::vector<double>(dof, 0.0));
  out.waypoint_times.push_back(0.0);

  std::vector<double> delta(dof);
  for (std::size_t w = 1; w < waypoints.size(); ++w) {
    const std::vector<double>& a = out.positions.back();  // the previous stop, exactly
    const std::vector<double>& b = waypoints[w];
    double max_rate = INFINITY, max_accel = INFINITY;
    for (std::size_t j = 0; j < dof; ++j) {
      delta[j] = b[j] - a[j];
      const double travel = std::abs(delta[j]);
      if (travel == 0) continue;
      // Joint j moves delta_j · s(t): its velocity is delta_j s', its acceleration delta_j s''.
      max_rate = std::min(max_rate, limits.max_velocity[j] / travel);
      max_accel = std::min(max_accel, limits.max_acceleration[j] / travel);
    }
    if (!std::isfinite(max_rate)) continue;  // equal to the previous waypoint: one stop

    const SegmentProfile profile = SegmentProfile::fastest(max_rate, max_accel);
    const double fastest = profile.duration();
    // A whole number of periods; stretching time by k >= 1 divides speeds by k and accelerations
    // by k², so the limits still hold. The small slack keeps an exact multiple from gaining a step.
    const std::size_t steps = std::max<std::size_t>(1, std::size_t(std::ceil(fastest / dt - 1e-9)));
    const double stretch = double(steps) * dt / fastest;
    const std::vector<double> start = a;  // `a` refers into out.positions, which grows below
    for (std::size_t m = 1; m <= steps; ++m) {
      std::vector<double> q(dof), v(dof);
      if (m == steps) {
        q = b;
        std::fill(v.begin(), v.end(), 0.0);
      } else {
        double s, rate;
        profile.evaluate(double(m) * dt / stretch, s, rate);
        for (std::size_t j = 0; j < dof; ++j) {
          q[j] = start[j] + delta[j] * s;
          v[j] = delta[j] * rate / stretch;
        }
      }
      push(index + m, std::move(q), std::move(v));
    }
    index += steps;
    out.waypoint_times.push_back(out.times.back());
  }
  return out;
}

void validate(const TimedTrajectory& t, std::string_view what) {
  const std::string w(what);
  if (t.times.empty()) throw InvalidInput(w + ": no samples");
  if (t.positions.size() != t.times.size() || t.velocities.size() != t.times.size())
    throw InvalidInput(w + ": " + std::to_string(t.times.size()) + " times, " +
                       std::to_string(t.positions.size()) + " positions, " +
                       std::to_string(t.velocities.size()) + " velocities, expected equal counts");
  const std::size_t dof = t.positions.front().size();
  if (dof == 0) throw InvalidInput(w + ": sample 0 has no joint values");
  if (!t.joint_names.empty() && t.joint_names.size() != dof)
    throw InvalidInput(w + ": " + std::to_string(t.joint_names.size()) + " joint names for " +
                       std::to_string(dof) + " joints");
  for (std::size_t j = 0; j < t.joint_names.size(); ++j)
    if (!good_name(t.joint_names[j]))
      throw InvalidInput(
          w + ": joint name " + std::to_string(j) + " '" + t.joint_names[j] +
          "', expected non-empty without spaces, commas, quotes, backslashes or '#'");
  for (std::size_t k = 0; k < t.times.size(); ++k) {
    const std::string at = w + ": sample " + std::to_string(k) + ": ";
    if (!std::isfinite(t.times[k])) throw InvalidInput(at + "time is not finite");
    if (k > 0 && !(t.times[k] > t.times[k - 1]))
      throw InvalidInput(at + "time " + shortest_text(t.times[k]) + " s, expected > the previous " +
                         shortest_text(t.times[k - 1]) + " s");
    if (t.positions[k].size() != dof || t.velocities[k].size() != dof)
      throw InvalidInput(at + std::to_string(t.positions[k].size()) + " positions and " +
                         std::to_string(t.velocities[k].size()) + " velocities, expected " +
                         std::to_string(dof));
    for (std::size_t j = 0; j < dof; ++j)
      if (!std::isfinite(t.positions[k][j]) || !std::isfinite(t.velocities[k][j]))
        throw InvalidInput(at + "joint " + std::to_string(j) + " is not finite");
  }
  for (std::size_t k = 0; k < t.waypoint_times.size(); ++k)
    if (!std::isfinite(t.waypoint_times[k]))
      throw InvalidInput(w + ": waypoint time " + std::to_string(k) + " is not finite");
  if (!std::isfinite(t.gripper_opening) || t.gripper_opening < 0)
    throw InvalidInput(w + ": gripper opening " + shortest_text(t.gripper_opening) +
                       ", expected a finite value >= 0 (m)");
}

TrajectoryPoint sample(const TimedTrajectory& t, double time) {
  if (t.times.empty()) throw InvalidInput("sample: empty trajectory");
  if (!std::isfinite(time)) throw InvalidInput("sample: time is not finite");
  const std::size_t dof = t.positions.front().size();
  if (time <= t.times.front()) return {t.positions.front(), t.velocities.front()};
  if (time >= t.times.back()) return {t.positions.back(), t.velocities.back()};
  // The sample interval [k, k + 1] holding `time`.
  const std::size_t k1 =
      std::size_t(std::upper_bound(t.times.begin(), t.times.end(), time) - t.times.begin());
  const std::size_t k0 = k1 - 1;
  if (time == t.times[k0]) return {t.positions[k0], t.velocities[k0]};
  const double h = t.times[k1] - t.times[k0];
  const double u = (time - t.times[k0]) / h;
  // Cubic Hermite basis and derivatives (in u).
  const double h00 = (1 + 2 * u) * (1 - u) * (1 - u), h10 = u * (1 - u) * (1 - u);
  const double h01 = u * u * (3 - 2 * u), h11 = u * u * (u - 1);
  const double d00 = 6 * u * u - 6 * u, d10 = 3 * u * u - 4 * u + 1;
  const double d01 = -d00, d11 = 3 * u * u - 2 * u;
  TrajectoryPoint p{std::vector<double>(dof), std::vector<double>(dof)};
  for (std::size_t j = 0; j < dof; ++j) {
    const double q0 = t.positions[k0][j], q1 = t.positions[k1][j];
    const double v0 = t.velocities[k0][j], v1 = t.velocities[k1][j];
    p.position[j] = h00 * q0 + h10 * h * v0 + h01 * q1 + h11 * h * v1;
    p.velocity[j] = (d00 * q0 + d01 * q1) / h + d10 * v0 + d11 * v1;
  }
  return p;
}

// ---- JSON ----

void write_trajectory_json(const TimedTrajectory& t, const std::filesystem::path& path) {
  validate(t, path.string());
  const auto row = [](const std::vector<double>& values) {
    std::string s = "[";
    for (std::size_t j = 0; j < values.size(); ++j) s += (j ? ", " : "") + shortest_text(values[j]);
    return s + "]";
  };
  std::string text = "{\n  \"format\": \"" + std::string(kJsonFormat) +
                     "\",\n  \"version\": " + std::to_string(kJsonVersion) +
                     ",\n  \"joint_names\": [";
  for (std::size_t j = 0; j < t.joint_names.size(); ++j)
    text += (j ? ", \"" : "\"") + t.joint_names[j] + "\"";
  text += "],\n  \"times\": " + row(t.times) + ",\n  \"positions\": [";
  for (std::size_t k = 0; k < t.size(); ++k)
    text += (k ? ",\n    " : "\n    ") + row(t.positions[k]);
  text += "\n  ],\n  \"velocities\": [";
  for (std::size_t k = 0; k < t.size(); ++k)
    text += (k ? ",\n    " : "\n    ") + row(t.velocities[k]);
  text += "\n  ],\n  \"waypoint_times\": " + row(t.waypoint_times) +
          ",\n  \"gripper_opening\": " + shortest_text(t.gripper_opening) + "\n}\n";
  write_file_atomically(path, std::span<const char>(text.data(), text.size()));
}

TimedTrajectory read_trajectory_json(const std::filesystem::path& path) {
  return parse_trajectory_json(read_file_bytes(path), path.string());
}

TimedTrajectory parse_trajectory_json(std::string_view text, const std::string& file) {
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    const std::size_t byte = std::min<std::size_t>(e.byte, text.size());
    const auto line =
        1 + std::count(text.begin(), text.begin() + std::ptrdiff_t(byte > 0 ? byte - 1 : 0), '\n');
    throw ParseError(file, line, std::string("invalid JSON: ") + e.what());
  } catch (const nlohmann::json::exception& e) {
    // e.g. out_of_range for a number beyond double (found by fuzzing:
    // tests/data/fuzz-regressions/trajectory_json/)
    throw ParseError(file, 0, std::string("invalid JSON: ") + e.what());
  }
  const auto fail = [&](const std::string& what) { return ParseError(file, 0, what); };
  if (!doc.is_object()) throw fail("expected a JSON object at the top level");
  const auto field = [&](const char* name) -> const nlohmann::json& {
    const auto it = doc.find(name);
    if (it == doc.end()) throw fail(std::string("missing field \"") + name + "\"");
    return *it;
  };
  if (!field("format").is_string() || field("format").get<std::string>() != kJsonFormat)
    throw fail(std::string("format: expected \"") + kJsonFormat + "\"");
  if (!field("version").is_number_integer() || field("version").get<int>() != kJsonVersion)
    throw fail("version: expected " + std::to_string(kJsonVersion));

  const auto numbers = [&](const nlohmann::json& j, const std::string& name) {
    if (!j.is_array()) throw fail(name + ": expected an array of numbers");
    std::vector<double> v;
    v.reserve(j.size());
    for (std::size_t i = 0; i < j.size(); ++i) {
      if (!j[i].is_number()) throw fail(name + "[" + std::to_string(i) + "]: expected a number");
      v.push_back(j[i].get<double>());
    }
    return v;
  };
  const auto rows = [&](const char* name) {
    const nlohmann::json& j = field(name);
    if (!j.is_array()) throw fail(std::string(name) + ": expected an array of arrays");
    std::vector<std::vector<double>> out;
    out.reserve(j.size());
    for (std::size_t i = 0; i < j.size(); ++i)
      out.push_back(numbers(j[i], std::string(name) + "[" + std::to_string(i) + "]"));
    return out;
  };

  TimedTrajectory t;
  const nlohmann::json& names = field("joint_names");
  if (!names.is_array()) throw fail("joint_names: expected an array of strings");
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (!names[i].is_string())
      throw fail("joint_names[" + std::to_string(i) + "]: expected a string");
    t.joint_names.push_back(names[i].get<std::string>());
  }
  t.times = numbers(field("times"), "times");
  t.positions = rows("positions");
  t.velocities = rows("velocities");
  if (doc.contains("waypoint_times"))
    t.waypoint_times = numbers(doc["waypoint_times"], "waypoint_times");
  if (doc.contains("gripper_opening")) {
    if (!doc["gripper_opening"].is_number()) throw fail("gripper_opening: expected a number");
    t.gripper_opening = doc["gripper_opening"].get<double>();
  }
  try {
    validate(t, "trajectory");
  } catch (const InvalidInput& e) {
    throw fail(e.what());
  }
  return t;
}

// ---- CSV ----

void write_trajectory_csv(const TimedTrajectory& t, const std::filesystem::path& path) {
  validate(t, path.string());
  const int dof = t.dof();
  write_atomically(path, [&](std::ostream& out) {
    out << "# partgrasp joint trajectory: time [s], positions [rad], velocities [rad/s]\n";
    out << "time";
    for (int j = 0; j < dof; ++j) out << ',' << csv_name(t, j) << ".position";
    for (int j = 0; j < dof; ++j) out << ',' << csv_name(t, j) << ".velocity";
    out << '\n';
    std::string line;
    for (std::size_t k = 0; k < t.size(); ++k) {
      line = shortest_text(t.times[k]);
      for (int j = 0; j < dof; ++j) line += ',' + shortest_text(t.positions[k][j]);
      for (int j = 0; j < dof; ++j) line += ',' + shortest_text(t.velocities[k][j]);
      line += '\n';
      out << line;
    }
  });
}

TimedTrajectory read_trajectory_csv(const std::filesystem::path& path) {
  return parse_trajectory_csv(read_file_bytes(path), path.string());
}

TimedTrajectory parse_trajectory_csv(std::string_view text, const std::string& file) {

  const auto split = [](std::string_view line) {
    std::vector<std::string_view> fields;
    std::size_t begin = 0;
    while (true) {
      const std::size_t comma = line.find(',', begin);
      std::string_view f = line.substr(
          begin, comma == std::string_view::npos ? std::string_view::npos : comma - begin);
      while (!f.empty() && (f.front() == ' ' || f.front() == '\t')) f.remove_prefix(1);
      while (!f.empty() && (f.back() == ' ' || f.back() == '\t')) f.remove_suffix(1);
      fields.push_back(f);
      if (comma == std::string_view::npos) break;
      begin = comma + 1;
    }
    return fields;
  };

  TimedTrajectory t;
  bool have_header = false;
  std::size_t dof = 0;
  std::int64_t line_number = 0;
  std::size_t begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + begin, end - begin);
    begin = end + 1;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.find_first_not_of(" \t") == std::string_view::npos || line.front() == '#') continue;
    const std::vector<std::string_view> fields = split(line);

    if (!have_header) {
      if (fields.front() != "time" || fields.size() < 3 || fields.size() % 2 == 0)
        throw ParseError(
            file, line_number,
            "header: expected \"time,<name>.position...,<name>.velocity...\" with as many "
            "velocity as position columns");
      dof = (fields.size() - 1) / 2;
      bool default_names = true;
      for (std::size_t j = 0; j < dof; ++j) {
        const std::string_view p = fields[1 + j], v = fields[1 + dof + j];
        constexpr std::string_view kPos = ".position", kVel = ".velocity";
        if (!p.ends_with(kPos) || !v.ends_with(kVel) ||
            p.substr(0, p.size() - kPos.size()) != v.substr(0, v.size() - kVel.size()) ||
            p.size() == kPos.size())
          throw ParseError(file, line_number,
                           "header column " + std::to_string(2 + j) + " '" + std::string(p) +
                               "' and column " + std::to_string(2 + dof + j) + " '" +
                               std::string(v) +
                               "': expected <name>.position and <name>.velocity of the same joint");
        const std::string name(p.substr(0, p.size() - kPos.size()));
        default_names = default_names && name == "j" + std::to_string(j);
        t.joint_names.push_back(name);
      }
      if (default_names) t.joint_names.clear();  // written for a trajectory without names
      have_header = true;
      continue;
    }

    if (fields.size() != 1 + 2 * dof)
      throw ParseError(
          file, line_number,
          std::to_string(fields.size()) + " columns, expected " + std::to_string(1 + 2 * dof));
    std::vector<double> values(fields.size());
    for (std::size_t c = 0; c < fields.size(); ++c) {
      const std::string_view f = fields[c];
      const auto r = std::from_chars(f.data(), f.data() + f.size(), values[c]);
      if (f.empty() || r.ec != std::errc() || r.ptr != f.data() + f.size() ||
          !std::isfinite(values[c]))
        throw ParseError(file, line_number,
                         "column " + std::to_string(c + 1) + ": '" + std::string(f) +
                             "', expected a finite number");
    }
    if (!t.times.empty() && !(values[0] > t.times.back()))
      throw ParseError(file, line_number,
                       "time " + std::string(fields[0]) + " s, expected > the previous line's " +
                           shortest_text(t.times.back()) + " s");
    t.times.push_back(values[0]);
    t.positions.emplace_back(values.begin() + 1, values.begin() + 1 + std::ptrdiff_t(dof));
    t.velocities.emplace_back(values.begin() + 1 + std::ptrdiff_t(dof), values.end());
  }
  if (!have_header)
    throw ParseError(file, 0, "no header line, expected \"time,<name>.position,...\"");
  if (t.times.empty()) throw ParseError(file, 0, "no samples after the header");
  try {
    validate(t, "trajectory");
  } catch (const InvalidInput& e) {
    throw ParseError(file, 0, e.what());
  }
  return t;
}

}  // namespace partgrasp
