// Pose files (TUM trajectory format), generated scan paths and truncated scans.
#include "partgrasp/pipeline/scan/scan_path.hpp"

#include <cmath>
#include <numbers>
#include <string>

#include <gtest/gtest.h>

#include "partgrasp/engine/error.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Runs `f`, expects a ParseError at `line` whose message contains `part`.
template <class F>
void expect_parse_error(F&& f, std::int64_t line, const std::string& part) {
  try {
    f();
    FAIL() << "expected ParseError containing '" << part << "'";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

template <class F>
void expect_invalid(F&& f, const std::string& part) {
  try {
    f();
    FAIL() << "expected InvalidInput containing '" << part << "'";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

void expect_looks_at(const Eigen::Isometry3d& X_WS, const Eigen::Vector3d& centre) {
  const Eigen::Matrix3d R = X_WS.linear();
  EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  const Eigen::Vector3d to_centre = (centre - X_WS.translation()).normalized();
  EXPECT_GT(to_centre.dot(R.col(2)), 1.0 - 1e-12);  // z axis points at the centre
  EXPECT_NEAR(R.col(0).z(), 0.0, 1e-12);            // x horizontal
  EXPECT_LT(R.col(1).z(), 1e-12);                   // y (image down) points down or level
}

TEST(PoseFile, RoundTripKeepsTimestampsAndPoses) {
  HemispherePath h;
  h.centre = {0.1, -0.2, 0.75};
  const std::vector<StampedPose> poses =
      stamp_poses(hemisphere_scan_path(h), 1305031102.160407, 0.01);
  test::TempDir dir;
  write_pose_file(dir / "poses.txt", poses);
  const std::vector<StampedPose> back = read_pose_file(dir / "poses.txt");
  ASSERT_EQ(back.size(), poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    EXPECT_EQ(back[i].timestamp, poses[i].timestamp);
    EXPECT_LT((back[i].X_WS.matrix() - poses[i].X_WS.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(PoseFile, ReadsTumConventions) {
  // Comments, blank lines, tabs, CRLF, a quaternion with rounded digits; qx qy qz qw order.
  const std::string text =
      "# ground truth trajectory\n"
      "# timestamp tx ty tz qx qy qz qw\n"
      "\n"
      "1.5 1 2 3 0 0 0 1\r\n"
      "1.51\t-1 0 0.5  0 0 0.7071 0.7071 # 90 degrees about z\n";
  const auto poses = parse_pose_text(text, "t.txt");
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_EQ(poses[0].timestamp, 1.5);
  EXPECT_TRUE(poses[0].X_WS.linear().isIdentity(1e-15));
  EXPECT_EQ(poses[0].X_WS.translation(), Eigen::Vector3d(1, 2, 3));
  const Eigen::Matrix3d Rz =
      Eigen::AngleAxisd(90 * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_LT((poses[1].X_WS.linear() - Rz).cwiseAbs().maxCoeff(), 1e-12);  // normalised
  EXPECT_EQ(poses[1].X_WS.translation(), Eigen::Vector3d(-1, 0, 0.5));
}

TEST(PoseFile, BadLinesNameFileAndLine) {
  const std::string good = "# header\n0 0 0 0 0 0 0 1\n";
  const auto parse = [&](const std::string& bad) {
    return [=] { parse_pose_text(good + bad, "path.txt"); };
  };
  expect_parse_error(parse("1 0 0 0 0 0 1\n"), 3, "path.txt line 3: 7 fields, expected 8");
  expect_parse_error(parse("1 0 0 0 0 0 0 1 9\n"), 3, "9 fields, expected 8");
  expect_parse_error(parse("1 0 abc 0 0 0 0 1\n"), 3, "ty: 'abc', expected a number");
  expect_parse_error(parse("1 0 0 nan 0 0 0 1\n"), 3, "tz: 'nan', expected a finite number");
  expect_parse_error(parse("inf 0 0 0 0 0 0 1\n"), 3, "timestamp: 'inf', expected a finite");
  expect_parse_error(parse("1 0 0 0 0 0 0 0\n"), 3, "zero length");
  expect_parse_error(parse("0 0 0 0 0 0 0 1\n"), 3, "timestamp 0 is not greater than");
  expect_parse_error(parse("-1 0 0 0 0 0 0 1\n"), 3, "not greater than the previous one (0)");
  expect_parse_error([] { read_pose_file("/nonexistent/partgrasp/poses.txt"); }, 0, "cannot open");
}

TEST(PoseFile, WriterRefusesBadPoses) {
  std::vector<StampedPose> poses(2);
  poses[1].timestamp = 1;
  poses[1].X_WS.linear() *= 2;  // not orthonormal
  expect_invalid([&] { pose_text(poses); }, "pose 1: the rotation is not proper");
  poses[1].X_WS.linear() = Eigen::Vector3d(1, 1, -1).asDiagonal();  // a reflection
  expect_invalid([&] { pose_text(poses); }, "pose 1: the rotation is not proper");
  poses[1].X_WS.setIdentity();
  poses[1].timestamp = 0;
  expect_invalid([&] { pose_text(poses); }, "pose 1: timestamp 0 is not greater");
  poses[1].timestamp = 1;
  poses[0].X_WS.translation().x() = std::nan("");
  expect_invalid([&] { pose_text(poses); }, "pose 0: the pose has a non-finite entry");
  test::TempDir dir;
  EXPECT_THROW(write_pose_file(dir / "p.txt", poses), InvalidInput);
  EXPECT_FALSE(std::filesystem::exists(dir / "p.txt"));
  expect_invalid([] { stamp_poses({}, 0, 0); }, "period");
}

TEST(ScanPathGenerator, ArcPosesLookAtTheCentreAtTheirDistanceAndElevation) {
  const Eigen::Vector3d centre(0.2, -0.1, 0.7);
  const double distance = 0.65, elevation = 38;
  const auto poses = arc_scan_path(centre, distance, elevation, -90, 90, 7);
  ASSERT_EQ(poses.size(), 7u);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    expect_looks_at(poses[i], centre);
    const Eigen::Vector3d d = poses[i].translation() - centre;
    EXPECT_NEAR(d.norm(), distance, 1e-12);
    EXPECT_NEAR(std::asin(d.z() / d.norm()) / kDeg, elevation, 1e-9);
    EXPECT_NEAR(std::atan2(d.y(), d.x()) / kDeg, -90.0 + 30.0 * double(i), 1e-9);
  }
  // Straight above: radius 0, still a proper pose looking down.
  const auto top = arc_scan_path(centre, 0.5, 90, 0, 0, 1);
  expect_looks_at(top[0], centre);
  EXPECT_NEAR((top[0].translation() - centre - Eigen::Vector3d(0, 0, 0.5)).norm(), 0, 1e-12);

  expect_invalid([&] { arc_scan_path(centre, 0, 40, 0, 90, 3); }, "distance");
  expect_invalid([&] { arc_scan_path(centre, 0.5, 0, 0, 90, 3); }, "elevation_deg");
  expect_invalid([&] { arc_scan_path(centre, 0.5, 91, 0, 90, 3); }, "elevation_deg");
  expect_invalid([&] { arc_scan_path(centre, 0.5, 40, 0, 90, 0); }, "count");
  expect_invalid([&] { arc_scan_path(centre, 0.5, 40, std::nan(""), 90, 3); }, "start_deg");
}

TEST(ScanPathGenerator, HemisphereRingsAlternateDirection) {
  HemispherePath h;
  h.centre = {0, 0, 0.1};
  h.distance = 0.8;
  h.elevations_deg = {30, 50, 70};
  h.start_deg = 0;
  h.end_deg = 180;
  h.poses_per_ring = 5;
  const auto poses = hemisphere_scan_path(h);
  ASSERT_EQ(poses.size(), 15u);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    expect_looks_at(poses[i], h.centre);
    const Eigen::Vector3d d = poses[i].translation() - h.centre;
    EXPECT_NEAR(d.norm(), 0.8, 1e-12);
    EXPECT_NEAR(std::asin(d.z() / d.norm()) / kDeg, h.elevations_deg[i / 5], 1e-9);
    const double azimuth = std::atan2(d.y(), d.x()) / kDeg;
    const double k = double(i % 5);
    EXPECT_NEAR(azimuth, (i / 5) % 2 == 0 ? 45.0 * k : 180.0 - 45.0 * k, 1e-9) << i;
  }
  h.elevations_deg = {};
  expect_invalid([&] { hemisphere_scan_path(h); }, "elevations_deg");
  h.elevations_deg = {40, -5};
  expect_invalid([&] { hemisphere_scan_path(h); }, "elevations_deg[1]");
}

TEST(ScanPathGenerator, DefaultPathStaysInSensorRangeOfTheTable) {
  Scene scene;
  scene.table.height = 0.72;
  const auto poses = default_scan_path(scene);
  EXPECT_GE(poses.size(), 24u);
  EXPECT_LE(poses.size(), 36u);
  const Eigen::Vector3d centre(0, 0, 0.72);
  for (const auto& X : poses) {
    expect_looks_at(X, centre);
    const Eigen::Vector3d d = X.translation() - centre;
    // 0.9 m: far enough that objects on the table stay beyond the viewpoint filter's
    // r_min = 0.5 m, near enough that the far corners stay in the sensor's 2 m.
    EXPECT_NEAR(d.norm(), 0.9, 1e-12);
    const double el = std::asin(d.z() / d.norm()) / kDeg;
    EXPECT_GE(el, 35 - 1e-9);
    EXPECT_LE(el, 55 + 1e-9);
    // Every table corner lies in front of the sensor within its 2 m range.
    for (double x : {-0.4, 0.4})
      for (double y : {-0.3, 0.3}) {
        const Eigen::Vector3d p_S = X.inverse() * Eigen::Vector3d(x, y, 0.72);
        EXPECT_GT(p_S.z(), 0.0);
        EXPECT_LT(p_S.norm(), 2.0);
      }
  }
  // A bigger table moves the sensors out.
  scene.table.size = {1.6, 1.2};
  const auto far = default_scan_path(scene);
  EXPECT_NEAR((far[0].translation() - centre).norm(), 1.4, 1e-12);
}

TEST(TruncatePath, TakesTheFirstCeilFraction) {
  std::vector<Eigen::Isometry3d> poses(32, Eigen::Isometry3d::Identity());
  for (std::size_t i = 0; i < poses.size(); ++i) poses[i].translation().x() = double(i);
  for (const auto& [c, n] : std::vector<std::pair<double, std::size_t>>{
           {0.25, 8}, {0.5, 16}, {0.75, 24}, {1.0, 32}, {0.1, 4}, {1e-9, 1}, {0.99, 32}}) {
    const auto part = truncate_path(poses, c);
    ASSERT_EQ(part.size(), n) << c;
    for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(part[i].translation().x(), double(i));
  }
  EXPECT_EQ(truncated_count(10, 0.3), 3u);  // 0.3 * 10 is 3.0000000000000004
  EXPECT_EQ(truncated_count(10, 0.25), 3u);
  EXPECT_EQ(truncated_count(0, 0.5), 0u);
  const std::vector<StampedPose> stamped = stamp_poses(poses);
  EXPECT_EQ(truncate_path(stamped, 0.5).size(), 16u);
  for (double bad : {0.0, -0.25, 1.0000001, std::nan(""), double(INFINITY)})
    expect_invalid([&] { truncate_path(poses, bad); }, "completeness");
}

}  // namespace
}  // namespace partgrasp
