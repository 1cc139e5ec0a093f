// Writes the viewer test page: a fixed scene with every kind of layer, the input of
// check_page.mjs and of the reference picture tests/data/viewer/reference.png.
//
//   viewer_make_fixture_page OUT.html
//
// The scene: a table (mesh), a labelled surfel map of a mug (synth cup, seed 7, 6000 points on
// the table), three grasp candidates on it (the chosen one over the rim), the builtin ur5 and a
// 5-waypoint path from a home pose to the chosen grasp (inverse kinematics, then forward
// kinematics per waypoint), seen from a fixed camera. Every value is fixed, so the page is the
// same bytes on every run.
#include <array>
#include <cmath>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <iostream>
#include <limits>
#include <numbers>
#include <vector>

#include <Eigen/Geometry>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/mesh_to_surfels.hpp"
#include "partgrasp/pipeline/motion/kinematics.hpp"
#include "partgrasp/pipeline/motion/urdf_robot.hpp"
#include "partgrasp/pipeline/plan/viewer_page.hpp"
#include "partgrasp/pipeline/synth/object_families.hpp"

namespace {

using partgrasp::ViewerGrasp;
using partgrasp::ViewerMesh;
using partgrasp::ViewerPoints;
using partgrasp::ViewerScene;

// A box mesh [min, max] (12 triangles, outward).
ViewerMesh box_mesh(const std::string& name, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  ViewerMesh mesh;
  mesh.name = name;
  for (int i = 0; i < 8; ++i)
    mesh.vertices_W.push_back(
        {(i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z()});
  mesh.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                    {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return mesh;
}

// The gripper frame from an approach direction z and a closing direction x (made orthogonal).
Eigen::Isometry3d gripper_pose(const Eigen::Vector3d& p_W, const Eigen::Vector3d& approach_W,
                               const Eigen::Vector3d& closing_W) {
  const Eigen::Vector3d z = approach_W.normalized();
  const Eigen::Vector3d x = (closing_W - closing_W.dot(z) * z).normalized();
  Eigen::Isometry3d X_WG = Eigen::Isometry3d::Identity();
  X_WG.linear().col(0) = x;
  X_WG.linear().col(1) = z.cross(x);
  X_WG.linear().col(2) = z;
  X_WG.translation() = p_W;
  return X_WG;
}

ViewerScene fixture_scene(const partgrasp::RobotModel& robot) {
  ViewerScene scene;
  scene.title = "partgrasp viewer fixture: mug on a table";

  ViewerMesh table = box_mesh("table", {-0.30f, -0.50f, -0.03f}, {0.90f, 0.50f, 0.0f});
  table.rgb = {196, 182, 160};
  scene.meshes.push_back(table);

  // The mug on the table, turned so that the camera sees its handle (+x of its frame O) from the
  // side.
  const partgrasp::TriMesh cup = partgrasp::make_synth_object("cup", 7);
  const partgrasp::SurfelCloud samples = partgrasp::sample_surfels(cup, 6000, 1);
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  X_WO.linear() = Eigen::AngleAxisd(0.55, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X_WO.translation() = Eigen::Vector3d(0.50, 0.12, 0.0);
  const Eigen::Isometry3f X_WO_f = X_WO.cast<float>();
  ViewerPoints map;
  map.name = "surfel map";
  map.point_size_m = 0.006f;
  Eigen::Vector3f lo_O = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi_O = -lo_O;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Eigen::Vector3f p_O = samples.position(i);
    lo_O = lo_O.cwiseMin(p_O);
    hi_O = hi_O.cwiseMax(p_O);
    map.p_W.push_back(X_WO_f * p_O);
    const auto& rgb = samples.label_set.entries.at(samples.labels.at(i)).rgb;
    map.rgb.push_back({rgb[0], rgb[1], rgb[2]});
  }
  scene.clouds.push_back(map);
  for (const auto& entry : samples.label_set.entries)
    scene.legend.push_back({entry.name, {entry.rgb[0], entry.rgb[1], entry.rgb[2]}});

  // Grasps, in O: over the rim opposite the handle (chosen), over the rim at +y, and around
  // the body from -y.
  const double top = hi_O.z();
  const double rim = 0.5 * double(hi_O.y() - lo_O.y());  // the handle sticks out along x only
  const Eigen::Vector3d down(0, 0, -1);
  ViewerGrasp chosen;
  chosen.X_WG = X_WO * gripper_pose({-rim, 0, top - 0.02}, down, Eigen::Vector3d::UnitX());
  chosen.opening = 0.03;
  chosen.score = 0.92;
  chosen.chosen = true;
  ViewerGrasp rim_y;
  rim_y.X_WG = X_WO * gripper_pose({0, rim, top - 0.02}, down, Eigen::Vector3d::UnitY());
  rim_y.opening = 0.03;
  rim_y.score = 0.71;
  ViewerGrasp body;
  body.X_WG = X_WO * gripper_pose({0, -rim - 0.005, 0.5 * top}, Eigen::Vector3d::UnitY(),
                                  Eigen::Vector3d::UnitX());
  body.opening = 0.085;
  body.score = 0.44;
  scene.grasps = {chosen, rim_y, body};

  // The path: home to the chosen grasp in joint space, 5 waypoints 0.5 s apart. Of the IK
  // solutions (sorted, so the pick is deterministic), the nearest to home whose straight
  // joint-space path keeps the elbow and wrist above the table.
  scene.robot = &robot;
  const std::vector<double> q_home = {3.14159, -1.57, 1.57, -1.57, -1.57, 0.0};
  // Each joint turns the short way round (IK wraps its angles towards 0, home's base is at π).
  const auto joints_at = [&](const std::vector<double>& q_goal, double u) {
    std::vector<double> q(q_home.size());
    for (std::size_t j = 0; j < q.size(); ++j) {
      double end = q_home[j] + std::remainder(q_goal[j] - q_home[j], 2 * std::numbers::pi);
      if (end < robot.joints[j].lower || end > robot.joints[j].upper) end = q_goal[j];
      q[j] = (1 - u) * q_home[j] + u * end;
    }
    return q;
  };
  const auto stays_above_table = [&](const std::vector<double>& q_goal) {
    for (int step = 0; step <= 40; ++step) {
      const auto X_WL = partgrasp::link_poses(robot, joints_at(q_goal, step / 40.0));
      for (std::size_t l = 2; l < X_WL.size(); ++l)
        if (X_WL[l].translation().z() < 0.05) return false;
    }
    return true;
  };
  const auto solutions = partgrasp::solve_ik_or_throw(robot, chosen.X_WG);
  const std::vector<double>* q_goal = nullptr;
  for (const auto& q : solutions) {
    if (!stays_above_table(q)) continue;
    if (q_goal == nullptr || partgrasp::joint_distance_mod_turns(q, q_home) <
                                 partgrasp::joint_distance_mod_turns(*q_goal, q_home))
      q_goal = &q;
  }
  if (q_goal == nullptr)
    throw partgrasp::NoSolution("fixture: no IK solution keeps the arm above the table");
  for (int k = 0; k < 5; ++k)
    scene.path.push_back({0.5 * k, partgrasp::link_poses(robot, joints_at(*q_goal, k / 4.0))});

  scene.camera_eye_target_up =
      std::array<Eigen::Vector3d, 3>{Eigen::Vector3d(1.25, -0.95, 0.85),
                                     Eigen::Vector3d(0.30, 0.04, 0.28), Eigen::Vector3d::UnitZ()};
  return scene;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: " << argv[0] << " OUT.html\n";
    return 2;
  }
  try {
    const partgrasp::RobotModel robot = partgrasp::load_builtin_robot("ur5");
    const ViewerScene scene = fixture_scene(robot);
    partgrasp::write_viewer_page(argv[1], scene);
    std::cout << "wrote " << argv[1] << " (" << std::filesystem::file_size(argv[1]) << " bytes, "
              << scene.clouds[0].p_W.size() << " points, " << scene.grasps.size() << " grasps, "
              << robot.links.size() << " links, " << scene.path.size() << " waypoints)\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "viewer_make_fixture_page: " << e.what() << "\n";
    return 1;
  }
}
