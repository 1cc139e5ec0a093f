// Trapezoidal time parameterisation: limits at every sample (finite differences), waypoints
// hit exactly, known durations; JSON and CSV round trips and malformed files.
#include "partgrasp/pipeline/motion/trajectory.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/random.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

std::vector<std::vector<double>> random_path(SplitMix64& rng, int waypoints, int dof) {
  std::vector<std::vector<double>> path;
  for (int w = 0; w < waypoints; ++w) {
    std::vector<double> q(dof);
    for (double& v : q) v = rng.uniform(-2.0, 2.0);
    if (w > 0 && rng.uniform() < 0.5) {  // some segments leave a joint idle
      const std::uint32_t idle = rng.below(std::uint32_t(dof));
      q[idle] = path.back()[idle];
    }
    path.push_back(q);
  }
  // A tiny segment (triangle profile) and a repeated waypoint.
  path.push_back(path.back());
  path.push_back(path.back());
  path.back()[0] += 1e-3;
  return path;
}

TEST(Trajectory, RespectsLimitsAtEverySampleAndStopsAtWaypoints) {
  SplitMix64 rng(3);
  const int dof = 4;
  const JointLimits limits{{1.0, 0.5, 2.0, 3.0}, {2.0, 1.0, 4.0, 0.7}};
  const auto path = random_path(rng, 8, dof);
  const double dt = 0.01;
  const TimedTrajectory t = time_parameterize(path, limits, {.sample_period = dt});
  validate(t);
  ASSERT_GT(t.size(), 100u);
  for (std::size_t k = 0; k < t.size(); ++k) EXPECT_NEAR(t.times[k], double(k) * dt, 1e-12);

  // Finite differences: the mean velocity over a period is at most the largest velocity, and the
  // second difference is a weighted mean of the acceleration, so both bound exactly.
  double peak_v = 0, peak_a = 0;  // as fractions of the limits
  for (std::size_t k = 0; k + 1 < t.size(); ++k)
    for (int j = 0; j < dof; ++j) {
      const double v = (t.positions[k + 1][j] - t.positions[k][j]) / dt;
      EXPECT_LE(std::abs(v), limits.max_velocity[j] * (1 + 1e-9) + 1e-12)
          << "sample " << k << " joint " << j;
      EXPECT_LE(std::abs(t.velocities[k][j]), limits.max_velocity[j] * (1 + 1e-9));
      peak_v = std::max(peak_v, std::abs(t.velocities[k][j]) / limits.max_velocity[j]);
      if (k == 0) continue;
      const double a =
          (t.positions[k + 1][j] - 2 * t.positions[k][j] + t.positions[k - 1][j]) / (dt * dt);
      EXPECT_LE(std::abs(a), limits.max_acceleration[j] * (1 + 1e-6) + 1e-9)
          << "sample " << k << " joint " << j;
      peak_a = std::max(peak_a, std::abs(a) / limits.max_acceleration[j]);
      // The stored velocity agrees with the positions (central difference of a piecewise
      // quadratic: error at most a·dt/2).
      const double central = (t.positions[k + 1][j] - t.positions[k - 1][j]) / (2 * dt);
      EXPECT_NEAR(central, t.velocities[k][j], limits.max_acceleration[j] * dt);
    }
  // Not trivially slow: some joint gets close to its limits.
  EXPECT_GT(peak_v, 0.9);
  EXPECT_GT(peak_a, 0.8);

  // Stops: one per distinct consecutive waypoint, at the waypoint exactly, at rest.
  ASSERT_EQ(t.waypoint_times.size(), path.size() - 1);  // one repeat merged
  std::size_t w = 0;
  for (const double time : t.waypoint_times) {
    const std::size_t k = std::size_t(std::llround(time / dt));
    ASSERT_LT(k, t.size());
    EXPECT_EQ(t.times[k], time);
    if (w + 1 < path.size() && path[w + 1] == path[w]) ++w;  // the merged repeat
    EXPECT_EQ(t.positions[k], path[w]) << "waypoint " << w;
    EXPECT_EQ(t.velocities[k], std::vector<double>(dof, 0.0));
    ++w;
  }
  EXPECT_EQ(t.positions.back(), path.back());
}

TEST(Trajectory, KnownDurations) {
  const JointLimits one{{1.0}, {2.0}};
  // 1 rad at 1 rad/s, 2 rad/s²: 0.5 s up, 0.5 s cruise, 0.5 s down.
  TimedTrajectory t = time_parameterize(std::vector<std::vector<double>>{{0.0}, {1.0}}, one,
                                        {.sample_period = 0.01});
  EXPECT_NEAR(t.duration(), 1.5, 1e-12);
  EXPECT_NEAR(sample(t, 0.75).velocity[0], 1.0, 1e-9);  // cruising
  EXPECT_NEAR(sample(t, 0.75).position[0], 0.5, 1e-9);  // half way by symmetry
  // 0.1 rad: a triangle, 2·sqrt(0.1 / 2) = 0.4472 s, rounded up to 0.45 s.
  t = time_parameterize(std::vector<std::vector<double>>{{0.0}, {0.1}}, one,
                        {.sample_period = 0.01});
  EXPECT_NEAR(t.duration(), 0.45, 1e-12);
  // Two joints: the slower one sets the pace and both arrive together.
  const JointLimits two{{1.0, 1.0}, {2.0, 2.0}};
  t = time_parameterize(std::vector<std::vector<double>>{{0.0, 0.0}, {1.0, -0.5}}, two,
                        {.sample_period = 0.01});
  EXPECT_NEAR(t.duration(), 1.5, 1e-12);
  for (std::size_t k = 0; k < t.size(); ++k)
    EXPECT_NEAR(t.positions[k][1], -0.5 * t.positions[k][0], 1e-12);
  // One waypoint (or all equal): a single sample at rest.
  t = time_parameterize(std::vector<std::vector<double>>{{0.3}, {0.3}}, one);
  EXPECT_EQ(t.size(), 1u);
  EXPECT_EQ(t.duration(), 0.0);
}

TEST(Trajectory, SampleInterpolatesBetweenSamples) {
  const JointLimits limits{{1.0, 2.0}, {2.0, 3.0}};
  const TimedTrajectory t = time_parameterize(
      std::vector<std::vector<double>>{{0.0, 0.0}, {1.0, -1.0}, {0.2, 0.4}}, limits);
  for (std::size_t k = 0; k < t.size(); k += 7) {
    const TrajectoryPoint p = sample(t, t.times[k]);
    EXPECT_EQ(p.position, t.positions[k]);
    EXPECT_EQ(p.velocity, t.velocities[k]);
  }
  EXPECT_EQ(sample(t, -1.0).position, t.positions.front());
  EXPECT_EQ(sample(t, 1e9).position, t.positions.back());
  // Between samples: close to the neighbours, continuous.
  for (std::size_t k = 0; k + 1 < t.size(); k += 5) {
    const double mid = 0.5 * (t.times[k] + t.times[k + 1]);
    const TrajectoryPoint p = sample(t, mid);
    for (int j = 0; j < 2; ++j) {
      const double lo = std::min(t.positions[k][j], t.positions[k + 1][j]);
      const double hi = std::max(t.positions[k][j], t.positions[k + 1][j]);
      EXPECT_GE(p.position[j], lo - 1e-6);
      EXPECT_LE(p.position[j], hi + 1e-6);
      EXPECT_LE(std::abs(p.velocity[j]), limits.max_velocity[j] * 1.01);
    }
  }
  EXPECT_THROW(sample(TimedTrajectory{}, 0.0), InvalidInput);
  EXPECT_THROW(sample(t, NAN), InvalidInput);
}

TEST(Trajectory, JsonAndCsvRoundTrip) {
  SplitMix64 rng(11);
  const std::vector<std::string> names{"shoulder_pan", "shoulder_lift", "elbow"};
  TimedTrajectory t = time_parameterize(random_path(rng, 4, 3), {{1.0, 1.5, 2.0}, {2.0, 2.0, 3.0}},
                                        {.sample_period = 0.008}, names);
  ASSERT_EQ(t.joint_names, names);
  t.gripper_opening = 0.0425;
  const test::TempDir dir("partgrasp-trajectory");

  write_trajectory_json(t, dir / "t.json");
  const TimedTrajectory j = read_trajectory_json(dir / "t.json");
  EXPECT_EQ(j.joint_names, t.joint_names);
  EXPECT_EQ(j.times, t.times);  // shortest round-trip form: bit for bit
  EXPECT_EQ(j.positions, t.positions);
  EXPECT_EQ(j.velocities, t.velocities);
  EXPECT_EQ(j.waypoint_times, t.waypoint_times);
  EXPECT_EQ(j.gripper_opening, t.gripper_opening);

  write_trajectory_csv(t, dir / "t.csv");
  const TimedTrajectory c = read_trajectory_csv(dir / "t.csv");
  EXPECT_EQ(c.joint_names, t.joint_names);
  EXPECT_EQ(c.times, t.times);
  EXPECT_EQ(c.positions, t.positions);
  EXPECT_EQ(c.velocities, t.velocities);
  EXPECT_TRUE(c.waypoint_times.empty());  // not in CSV

  // Without names: written as j0, j1, ... and read back as none.
  t.joint_names.clear();
  write_trajectory_csv(t, dir / "unnamed.csv");
  EXPECT_TRUE(read_trajectory_csv(dir / "unnamed.csv").joint_names.empty());
  write_trajectory_json(t, dir / "unnamed.json");
  EXPECT_TRUE(read_trajectory_json(dir / "unnamed.json").joint_names.empty());

  // Writers validate.
  t.times[2] = t.times[1];
  EXPECT_THROW(write_trajectory_csv(t, dir / "bad.csv"), InvalidInput);
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.csv"));
}

// The ParseError's line for `text` read as CSV (-1 if it reads).
std::int64_t csv_error_line(const test::TempDir& dir, const std::string& text,
                            std::string* message = nullptr) {
  test::write_text(dir / "x.csv", text);
  try {
    read_trajectory_csv(dir / "x.csv");
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), (dir / "x.csv").string());
    if (message) *message = e.what();
    return e.line();
  }
  return -1;
}

TEST(Trajectory, BadCsvFilesNameTheLine) {
  const test::TempDir dir("partgrasp-trajectory");
  const std::string header = "# comment\ntime,a.position,b.position,a.velocity,b.velocity\n";
  EXPECT_EQ(csv_error_line(dir, header + "0,1,2,0,0\n0.1,1,2,0,0\n"), -1);        // fine
  EXPECT_EQ(csv_error_line(dir, header + "0,1,2,0,0\r\n\n0.1,1,2,0,0\r\n"), -1);  // CRLF, blank
  // Each bad file: the line (0 when the file as a whole is wrong) and what was expected; the
  // file itself is checked by csv_error_line.
  const struct {
    std::string text;
    std::int64_t line;
    std::string expected;
  } cases[] = {
      {header + "0,1,2,0,0\n0.1,1,x,0,0\n", 4, "column 3: 'x', expected a finite number"},
      {header + "0,1,2,0\n", 3, "4 columns, expected 5"},
      {header + "0,1,2,0,0\n0,1,2,0,0\n", 4, "time 0 s, expected > the previous line's 0 s"},
      {header + "0,1,2,nan,0\n", 3, "column 4: 'nan', expected a finite number"},
      {header + "0,1,2,0,0 7\n", 3, "column 5: '0 7', expected a finite number"},
      {"t,a.position,a.velocity\n0,0,0\n", 1, "header: expected \"time,<name>.position..."},
      {"time,a.position,b.velocity\n0,0,0\n", 1,
       "header column 2 'a.position' and column 3 'b.velocity': expected <name>.position and "
       "<name>.velocity of the same joint"},
      {"time,a.position,a.velocity,b.position\n", 1, "with as many velocity as position columns"},
      {"# nothing\n", 0, "no header line, expected \"time,<name>.position,...\""},
      {header, 0, "no samples after the header"},
  };
  for (const auto& c : cases) {
    std::string message;
    EXPECT_EQ(csv_error_line(dir, c.text, &message), c.line) << c.text;
    EXPECT_NE(message.find(c.expected), std::string::npos) << message;
    if (c.line > 0) {
      EXPECT_NE(message.find("x.csv line " + std::to_string(c.line) + ": "), std::string::npos)
          << message;
    }
  }
  const std::string missing =
      test::error_of<ParseError>([&] { read_trajectory_csv(dir / "missing.csv"); });
  EXPECT_NE(missing.find((dir / "missing.csv").string() + ": cannot open"), std::string::npos)
      << missing;
}

TEST(Trajectory, BadJsonFilesAreParseErrors) {
  const test::TempDir dir("partgrasp-trajectory");
  // The message for `text`, which must start with the file's name ("" when it reads).
  const auto error = [&](const std::string& text) -> std::string {
    test::write_text(dir / "x.json", text);
    try {
      read_trajectory_json(dir / "x.json");
    } catch (const ParseError& e) {
      const std::string m = e.what();
      EXPECT_EQ(e.file(), (dir / "x.json").string());
      EXPECT_TRUE(m.starts_with((dir / "x.json").string())) << m;
      return m;
    }
    return "";
  };
  const std::string good =
      R"({"format": "partgrasp-joint-trajectory", "version": 1, "joint_names": ["a"], "times": [0, 0.5],)"
      R"( "positions": [[0], [1]], "velocities": [[0], [0]]})";
  EXPECT_EQ(error(good), "");
  EXPECT_NE(error("{\n\"format\": \n"), "");  // syntax
  // A number beyond a double: nlohmann throws out_of_range, not parse_error (a fuzzing finding).
  std::string s = good;
  s.replace(s.find("[0, 0.5]"), 8, "[0, 1e400]");
  EXPECT_NE(error(s).find("invalid JSON"), std::string::npos) << error(s);
  EXPECT_NE(error(R"({"format": "other", "version": 1})")
                .find("format: expected \"partgrasp-joint-trajectory\""),
            std::string::npos);
  s = good;
  s.replace(s.find("\"version\": 1"), 12, "\"version\": 2");
  EXPECT_NE(error(s).find("version: expected 1"), std::string::npos) << error(s);
  s = good;
  s.replace(s.find("[[0], [1]]"), 10, "[[0], [1, 2]]");
  EXPECT_NE(error(s).find("sample 1"), std::string::npos) << error(s);
  s = good;
  s.replace(s.find("[[0], [1]]"), 10, "[[0], [\"1\"]]");
  EXPECT_NE(error(s).find("positions[1][0]: expected a number"), std::string::npos) << error(s);
  s = good;
  s.replace(s.find("[0, 0.5]"), 8, "[0.5, 0]");
  EXPECT_NE(error(s).find("expected > the previous"), std::string::npos) << error(s);
  s = good;
  s.replace(s.find("}"), 1, ", \"gripper_opening\": -0.01}");
  EXPECT_NE(error(s).find("gripper opening -0.01, expected a finite value >= 0"), std::string::npos)
      << error(s);
  s = good;
  s.replace(s.find("}"), 1, ", \"gripper_opening\": \"wide\"}");
  EXPECT_NE(error(s).find("gripper_opening: expected a number"), std::string::npos) << error(s);
  s = good;
  s.replace(s.find(", \"velocities\": [[0], [0]]"), 26, "");
  EXPECT_NE(error(s).find("missing field \"velocities\""), std::string::npos) << error(s);

  test::write_text(dir / "lines.json",
                   "{\n  \"format\": \"partgrasp-joint-trajectory\",\n  \"version\": ]\n}");
  try {
    read_trajectory_json(dir / "lines.json");
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_NE(std::string(e.what()).find("lines.json line 3: invalid JSON"), std::string::npos)
        << e.what();
  }
  const std::string missing =
      test::error_of<ParseError>([&] { read_trajectory_json(dir / "missing.json"); });
  EXPECT_NE(missing.find((dir / "missing.json").string() + ": cannot open"), std::string::npos)
      << missing;
}

TEST(Trajectory, RejectsBadInput) {
  const JointLimits one{{1.0}, {2.0}};
  EXPECT_THROW(time_parameterize(std::vector<std::vector<double>>{}, one), InvalidInput);
  EXPECT_THROW(time_parameterize(std::vector<std::vector<double>>{{0.0}, {0.0, 1.0}}, one),
               InvalidInput);
  EXPECT_THROW(time_parameterize(std::vector<std::vector<double>>{{0.0}, {NAN}}, one),
               InvalidInput);
  EXPECT_THROW(
      time_parameterize(std::vector<std::vector<double>>{{0.0}, {1.0}}, JointLimits{{0.0}, {1.0}}),
      InvalidInput);
  EXPECT_THROW(
      time_parameterize(std::vector<std::vector<double>>{{0.0}, {1.0}}, one, {.sample_period = 0}),
      InvalidInput);
  const std::vector<std::string> bad_names{"a b"};
  TimedTrajectory t =
      time_parameterize(std::vector<std::vector<double>>{{0.0}, {1.0}}, one, {}, bad_names);
  EXPECT_THROW(validate(t), InvalidInput);
  RobotModel robot;
  robot.joints.resize(2);
  robot.joints[0].max_velocity = 2;
  robot.joints[0].max_acceleration = 4;
  robot.joints[1].max_velocity = 1;
  robot.joints[1].max_acceleration = 3;
  const JointLimits half = joint_limits(robot, 0.5, 0.25);
  EXPECT_EQ(half.max_velocity, (std::vector<double>{1.0, 0.5}));
  EXPECT_EQ(half.max_acceleration, (std::vector<double>{1.0, 0.75}));
  EXPECT_THROW(joint_limits(robot, 1.5), InvalidInput);
}

}  // namespace
}  // namespace partgrasp
