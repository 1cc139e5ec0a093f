#include "partgrasp/pipeline/execution/mujoco_executor.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <set>
#include <sstream>
#include <utility>

#include <mujoco/mujoco.h>

#include "mujoco_errors.hpp"
#include "mujoco_render.hpp"
#include "seconds_text.hpp"

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/image_io.hpp"
#include "partgrasp/engine/mass_properties.hpp"
#include "partgrasp/pipeline/motion/kinematics.hpp"
#include "partgrasp/pipeline/synth/object_families.hpp"

namespace partgrasp {

namespace {

// Servo gains of the arm's joints and the fingers. The arm's joints get a reflected rotor
// inertia (armature) as a geared arm has; it also keeps the stiff servos stable at the 2 ms
// step (ω = sqrt(kp / (I + armature)) ≈ 100 rad/s at the wrist).
constexpr double kArmKp = 5000, kArmDamping = 150, kArmArmature = 0.5;  // N m/rad, N m s/rad
constexpr double kFingerKp = 2000, kFingerDamping = 200, kFingerArmature = 0.1;  // N/m, N s/m

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}
std::string vec(const Eigen::Vector3d& v) {
  return num(v.x()) + " " + num(v.y()) + " " + num(v.z());
}
std::string pose_attrs(const Eigen::Isometry3d& X) {
  const Eigen::Quaterniond q(X.rotation());
  return "pos=\"" + vec(X.translation()) + "\" quat=\"" + num(q.w()) + " " + num(q.x()) + " " +
         num(q.y()) + " " + num(q.z()) + "\"";
}

std::string shape_geom(const CollisionShape& s, const Eigen::Isometry3d& X_BS,
                       const std::string& name, const std::string& extra) {
  std::string type, size;
  switch (s.kind) {
    case CollisionShape::Kind::box:
      type = "box", size = vec(0.5 * s.size);
      break;
    case CollisionShape::Kind::cylinder:
      type = "cylinder", size = num(s.size.x()) + " " + num(0.5 * s.size.z());
      break;
    case CollisionShape::Kind::sphere:
      type = "sphere", size = num(s.size.x());
      break;
  }
  return "<geom name=\"" + name + "\" type=\"" + type + "\" size=\"" + size + "\" " +
         pose_attrs(X_BS) + extra + "/>\n";
}

bool is_finger(const CollisionShape& s) {
  return s.closing_axis_L.squaredNorm() > 0;
}

// The robot's finger shapes, one finger body each in the model (physics_mjcf names them
// finger_0, finger_1, ... in link and shape order).
int finger_count(const RobotModel& robot) {
  int n = 0;
  for (const RobotLink& link : robot.links)
    n += int(std::count_if(link.shapes.begin(), link.shapes.end(), is_finger));
  return n;
}

double smoothstep(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * (3 - 2 * s);
}

}  // namespace

PhysicsScene make_physics_scene(const Scene& scene, const std::filesystem::path& scene_dir,
                                const RobotModel& robot, const Eigen::Isometry3d& X_WB) {
  PhysicsScene p;
  p.table = scene.table;
  p.robot = robot;
  p.X_WB = X_WB;
  for (const SceneObject& o : scene.objects) {
    PhysicsObject po;
    po.name = o.name;
    po.category = o.category;
    po.mesh = scene_object_mesh(o, scene_dir);
    po.X_WO = o.X_WO;
    if (!o.family.empty())
      for (const ConvexPiece& piece : make_synth_member(o.family, o.seed).pieces)
        po.pieces.push_back(transformed(piece, o.X_WO));
    for (const LabelSet::Entry& e : po.mesh.label_set.entries) po.parts.push_back(e.name);
    p.objects.push_back(std::move(po));
  }
  return p;
}

std::string physics_mjcf(const PhysicsScene& scene, const MujocoOptions& options) {
  const RobotModel& robot = scene.robot;
  validate_robot_model(robot);
  std::ostringstream x;
  x << "<mujoco model=\"partgrasp\">\n"
    << "<compiler angle=\"radian\" inertiafromgeom=\"auto\" boundmass=\"0.001\" "
       "boundinertia=\"1e-6\"/>\n"
    // Elliptic friction cones with a high impratio: held objects do not creep in the fingers.
    << "<option timestep=\"" << num(options.timestep)
    << "\" gravity=\"0 0 -9.81\" cone=\"elliptic\" impratio=\"10\" jacobian=\"sparse\"/>\n"
    // Room for a few hundred contacts (objects of many boxes resting on the table). MuJoCo 2.2
    // allocates njmax² doubles whatever the Jacobian, and sizes the stack from njmax (1.4 GB
    // for 6000 rows): 2000 rows (32 MB) and a 16 MB stack. A run that fills them says so.
    << "<size njmax=\"2000\" nconmax=\"1000\" nstack=\"2000000\"/>\n"
    << "<visual><global offwidth=\"" << std::max(options.frame_width, 64) << "\" offheight=\""
    << std::max(options.frame_height, 64) << "\"/><quality shadowsize=\"2048\"/></visual>\n"
    << "<worldbody>\n"
    << "<light pos=\"0 -0.5 2\" dir=\"0 0.25 -1\" diffuse=\"0.8 0.8 0.8\"/>\n"
    << "<geom name=\"floor\" type=\"plane\" size=\"3 3 0.1\" pos=\"0 0 "
    << num(scene.table.height - 0.75) << "\" rgba=\"0.35 0.37 0.4 1\" contype=\"0\" "
    << "conaffinity=\"0\"/>\n";
  // The table: a static box whose top is z = height, which the arm collides with; the objects
  // rest on a plane at its top instead. MuJoCo's plane colliders are exact and give contact
  // patches for every shape, while its box-box collider can report a phantom deep contact for
  // boxes resting face to face (mujoco#3476): a piece flat on the table box was thrown off it.
  // Collision bits (a pair collides when contype of one meets conaffinity of the other):
  //   table_top plane 1/0, table box 4/0, robot 2/6, objects 2/3.
  const Table& t = scene.table;
  const std::string table_friction =
      " friction=\"" + num(options.object_friction) + " 0.005 0.0001\"";
  x << "<geom name=\"table\" type=\"box\" size=\"" << num(0.5 * t.size.x()) << " "
    << num(0.5 * t.size.y()) << " " << num(0.5 * t.thickness) << "\" pos=\"0 0 "
    << num(t.height - 0.5 * t.thickness) << "\"" << table_friction
    << " rgba=\"0.72 0.6 0.45 1\" contype=\"4\" conaffinity=\"0\"/>\n"
    << "<geom name=\"table_top\" type=\"plane\" size=\"" << num(0.5 * t.size.x()) << " "
    << num(0.5 * t.size.y()) << " 0.1\" pos=\"0 0 " << num(t.height) << "\"" << table_friction
    << " group=\"3\" rgba=\"0.72 0.6 0.45 0\" contype=\"1\" conaffinity=\"0\"/>\n";

  // The arm: link i + 1 is a child body of link i at the joint's origin, turning about its axis.
  const std::string arm_geom =
      " rgba=\"0.6 0.62 0.66 1\" density=\"1000\" contype=\"2\" conaffinity=\"6\"";
  const std::string finger_geom =
      " rgba=\"0.15 0.15 0.15 1\" density=\"1000\" condim=\"4\" contype=\"2\" "
      "conaffinity=\"6\" friction=\"" +
      num(options.finger_friction) + " 0.01 0.0001\"";
  int fingers = 0;
  x << "<body name=\"robot/" << robot.links[0].name << "\" " << pose_attrs(scene.X_WB) << ">\n";
  for (std::size_t i = 0; i < robot.links.size(); ++i) {
    const RobotLink& link = robot.links[i];
    if (i > 0) {
      const RobotJoint& j = robot.joints[i - 1];
      x << "<body name=\"robot/" << link.name << "\" " << pose_attrs(j.X_PJ) << ">\n"
        << "<joint name=\"" << j.name << "\" type=\"hinge\" axis=\"" << vec(j.axis)
        << "\" limited=\"true\" range=\"" << num(j.lower) << " " << num(j.upper) << "\" damping=\""
        << num(kArmDamping) << "\" armature=\"" << num(kArmArmature) << "\"/>\n";
    }
    for (std::size_t s = 0; s < link.shapes.size(); ++s) {
      const CollisionShape& shape = link.shapes[s];
      if (!is_finger(shape)) {
        x << shape_geom(shape, shape.X_LS, "robot/" + link.name + "/" + std::to_string(s),
                        arm_geom);
        continue;
      }
      // A finger: its own body on a slide joint along the closing axis (0 = open as modelled).
      const std::string name = "finger_" + std::to_string(fingers++);
      const Eigen::Vector3d axis_S = shape.X_LS.rotation().transpose() * shape.closing_axis_L;
      x << "<body name=\"robot/" << name << "\" " << pose_attrs(shape.X_LS) << ">\n"
        << "<joint name=\"" << name << "\" type=\"slide\" axis=\"" << vec(axis_S.normalized())
        << "\" limited=\"true\" range=\"0 " << num(0.5 * robot.gripper_opening) << "\" damping=\""
        << num(kFingerDamping) << "\" armature=\"" << num(kFingerArmature) << "\"/>\n"
        << shape_geom(shape, Eigen::Isometry3d::Identity(), "robot/" + name, finger_geom)
        << "</body>\n";
    }
    if (i + 1 == robot.links.size())
      x << "<site name=\"tool\" " << pose_attrs(robot.X_LT) << " size=\"0.005\"/>\n";
  }
  for (std::size_t i = 0; i < robot.links.size(); ++i) x << "</body>\n";
  if (fingers == 0)
    throw InvalidInput("physics_mjcf: robot '" + robot.name +
                       "' has no finger shapes (collision shapes with a closing axis)");

  // The objects: free bodies of part-labelled convex pieces. A generated object (its family's
  // pieces) takes mass and inertia from its closed mesh, with the body's origin at its centre of
  // mass; any other from its voxel boxes at the density (MuJoCo sums the geoms).
  std::ostringstream assets;
  for (std::size_t o = 0; o < scene.objects.size(); ++o) {
    const PhysicsObject& obj = scene.objects[o];
    const std::string prefix = "obj/" + std::to_string(o) + "/";
    auto geom_attrs = [&](int label) {
      std::uint8_t rgb[3] = {180, 180, 180};
      if (label >= 0) default_label_color(label, rgb);
      return " contype=\"2\" conaffinity=\"3\" friction=\"" + num(options.object_friction) +
             " 0.005 0.0001\" rgba=\"" + num(rgb[0] / 255.0) + " " + num(rgb[1] / 255.0) + " " +
             num(rgb[2] / 255.0) + " 1\"";
    };
    if (!obj.pieces.empty() && options.family_pieces) {
      const MassProperties mp = mesh_mass_properties(obj.mesh, options.object_density);
      const Eigen::Matrix3d& I = mp.inertia;
      x << "<body name=\"obj/" << o << "\" pos=\"" << vec(mp.com) << "\">\n<freejoint name=\"obj/"
        << o << "\"/>\n<inertial pos=\"0 0 0\" mass=\"" << num(mp.mass) << "\" fullinertia=\""
        << num(I(0, 0)) << " " << num(I(1, 1)) << " " << num(I(2, 2)) << " " << num(I(0, 1)) << " "
        << num(I(0, 2)) << " " << num(I(1, 2)) << "\"/>\n";
      Eigen::Isometry3d X_BW = Eigen::Isometry3d::Identity();
      X_BW.translation() = -mp.com;
      for (std::size_t k = 0; k < obj.pieces.size(); ++k) {
        const ConvexPiece piece = transformed(obj.pieces[k], X_BW);
        const std::string name = prefix + std::to_string(piece.label) + "/" + std::to_string(k);
        x << "<geom name=\"" << name << "\" ";
        switch (piece.shape) {
          case ConvexPiece::Shape::box:
            x << "type=\"box\" size=\"" << vec(piece.size) << "\" " << pose_attrs(piece.X_OP);
            break;
          case ConvexPiece::Shape::capsule:  // MuJoCo wants a length > 0: else a sphere
            if (piece.size.z() > 1e-7)
              x << "type=\"capsule\" size=\"" << num(piece.size.x()) << " " << num(piece.size.z())
                << "\" " << pose_attrs(piece.X_OP);
            else
              x << "type=\"sphere\" size=\"" << num(piece.size.x()) << "\" "
                << pose_attrs(piece.X_OP);
            break;
          case ConvexPiece::Shape::ellipsoid:
            x << "type=\"ellipsoid\" size=\"" << vec(piece.size) << "\" " << pose_attrs(piece.X_OP);
            break;
          case ConvexPiece::Shape::hull: {
            // A mesh of vertices only: MuJoCo collides its convex hull. The vertices are in
            // the body's frame, where MuJoCo places a mesh geom without pos and quat.
            const std::string mesh = "hull_" + std::to_string(o) + "_" + std::to_string(k);
            assets << "<mesh name=\"" << mesh << "\" vertex=\"";
            for (const Eigen::Vector3d& q : piece.points_P) assets << vec(piece.X_OP * q) << " ";
            assets << "\"/>\n";
            x << "type=\"mesh\" mesh=\"" << mesh << "\"";
            break;
          }
        }
        x << geom_attrs(piece.label) << "/>\n";
      }
      x << "</body>\n";
      continue;
    }
    const std::vector<PartBox> boxes = decompose_into_boxes(obj.mesh, options.boxes);
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
    for (const PartBox& b : boxes)
      lo = lo.cwiseMin(b.centre - b.half_size), hi = hi.cwiseMax(b.centre + b.half_size);
    const Eigen::Vector3d origin = 0.5 * (lo + hi);
    x << "<body name=\"obj/" << o << "\" pos=\"" << vec(origin) << "\">\n<freejoint name=\"obj/"
      << o << "\"/>\n";
    for (std::size_t b = 0; b < boxes.size(); ++b)
      x << "<geom name=\"" << prefix << boxes[b].label << "/" << b << "\" type=\"box\" size=\""
        << vec(boxes[b].half_size) << "\" pos=\"" << vec(boxes[b].centre - origin)
        << "\" density=\"" << num(options.object_density) << "\"" << geom_attrs(boxes[b].label)
        << "/>\n";
    x << "</body>\n";
  }
  x << "</worldbody>\n";

  // Pairs the robot model never checks (beyond parent and child, which MuJoCo skips itself).
  x << "<contact>\n";
  // Every pair the model allows, adjacent ones too: MuJoCo does not filter a parent welded to
  // the world (the base) from its child. The fingers were shapes of the last link, so they
  // inherit its allowed pairs.
  const int last = int(robot.links.size()) - 1;
  const auto exclude = [&](const std::string& a, const std::string& b) {
    x << "<exclude body1=\"robot/" << a << "\" body2=\"robot/" << b << "\"/>\n";
  };
  for (const std::array<int, 2>& p : robot.allowed_collisions) {
    exclude(robot.links[p[0]].name, robot.links[p[1]].name);
    const int other = p[1] == last ? p[0] : p[0] == last ? p[1] : -1;
    if (other >= 0)
      for (int f = 0; f < fingers; ++f)
        exclude(robot.links[other].name, "finger_" + std::to_string(f));
  }
  // Object pairs are excluded by body (MuJoCo 2.2 filters by body pair before it looks at any
  // geom pair; contype bits would still be tested per pair of boxes).
  if (!options.object_object_contacts)
    for (std::size_t a = 0; a < scene.objects.size(); ++a)
      for (std::size_t b = a + 1; b < scene.objects.size(); ++b)
        x << "<exclude body1=\"obj/" << a << "\" body2=\"obj/" << b << "\"/>\n";
  x << "</contact>\n<actuator>\n";
  for (const RobotJoint& j : robot.joints)
    x << "<position name=\"" << j.name << "\" joint=\"" << j.name << "\" kp=\"" << num(kArmKp)
      << "\"/>\n";
  for (int f = 0; f < fingers; ++f)
    x << "<position name=\"finger_" << f << "\" joint=\"finger_" << f << "\" kp=\""
      << num(kFingerKp) << "\" forcelimited=\"true\" forcerange=\"" << num(-options.finger_force)
      << " " << num(options.finger_force) << "\"/>\n";
  x << "</actuator>\n";
  if (!assets.str().empty()) x << "<asset>\n" << assets.str() << "</asset>\n";
  x << "</mujoco>\n";
  return x.str();
}

// ---- The compiled model and what each geom is ----

struct MujocoExecutor::Model {
  mjModel* m = nullptr;
  mjData* d = nullptr;
  // Owners: 0 = table, then robot links, fingers, then one per (object, part label + 1).
  std::vector<std::string> owner_name;
  std::vector<int> geom_owner;  // -1: never reported (the floor)
  int first_finger_owner = 0, first_object_owner = 0;
  std::vector<int> object_first_owner;  // per object
  std::vector<int> object_body;
  std::vector<int> arm_qpos, arm_dof, finger_qpos, finger_dof;
  int num_fingers = 0;

  ~Model() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }
  bool is_robot(int owner) const { return owner >= 1 && owner < first_object_owner; }
  bool is_finger(int owner) const {
    return owner >= first_finger_owner && owner < first_object_owner;
  }
  int object_of(int owner) const {
    if (owner < first_object_owner) return -1;
    const auto it = std::upper_bound(object_first_owner.begin(), object_first_owner.end(), owner);
    return int(it - object_first_owner.begin()) - 1;
  }
};

MujocoExecutor::MujocoExecutor(PhysicsScene scene, MujocoOptions options)
    : scene_(std::move(scene)), options_(std::move(options)), model_(std::make_unique<Model>()) {
  if (!(options_.timestep > 0) || !(options_.finger_force > 0) || !(options_.lift_height > 0) ||
      !(options_.lift_time > 0) || !(options_.hold_time >= 0) || !(options_.close_time > 0) ||
      !(options_.settle_time >= 0) || !(options_.object_density > 0) ||
      !(options_.frame_period > 0) || options_.approach_segments < 0)
    throw InvalidInput(
        "MujocoExecutor: timestep, finger_force, lift_height, lift_time, close_time, "
        "object_density and frame_period must be > 0, hold_time and settle_time >= 0");
  const std::string xml = physics_mjcf(scene_, options_);
  throw_on_mujoco_errors();

  // MuJoCo 2.2 reads models from files; a virtual file keeps the text in memory.
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* file = "partgrasp_scene.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), file, int(xml.size())) != 0)
    throw Error("MujocoExecutor: cannot make MuJoCo's virtual model file");
  std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), file)], xml.data(), xml.size());
  char error[1000] = "";
  Model& M = *model_;
  M.m = mj_loadXML(file, vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (M.m == nullptr)
    throw Error(std::string("MujocoExecutor: MuJoCo rejects the model: ") + error);
  M.d = mj_makeData(M.m);

  // Owners from the geom names.
  const RobotModel& robot = scene_.robot;
  M.owner_name.push_back("table");
  std::map<std::string, int> link_owner;
  for (const RobotLink& l : robot.links) {
    link_owner[l.name] = int(M.owner_name.size());
    M.owner_name.push_back("robot/" + l.name);
  }
  M.first_finger_owner = int(M.owner_name.size());
  M.num_fingers = finger_count(robot);
  for (int f = 0; f < M.num_fingers; ++f)
    M.owner_name.push_back("robot/finger_" + std::to_string(f));
  M.first_object_owner = int(M.owner_name.size());
  for (std::size_t o = 0; o < scene_.objects.size(); ++o) {
    const PhysicsObject& obj = scene_.objects[o];
    M.object_first_owner.push_back(int(M.owner_name.size()));
    M.owner_name.push_back(obj.name + "/(no part)");
    for (const std::string& part : obj.parts) M.owner_name.push_back(obj.name + "/" + part);
    M.object_body.push_back(mj_name2id(M.m, mjOBJ_BODY, ("obj/" + std::to_string(o)).c_str()));
  }
  M.geom_owner.assign(std::size_t(M.m->ngeom), -1);
  for (int g = 0; g < M.m->ngeom; ++g) {
    const std::string n = mj_id2name(M.m, mjOBJ_GEOM, g) ? mj_id2name(M.m, mjOBJ_GEOM, g) : "";
    if (n == "table" || n == "table_top") {
      M.geom_owner[g] = 0;
    } else if (n.rfind("robot/finger_", 0) == 0) {
      M.geom_owner[g] = M.first_finger_owner + std::stoi(n.substr(13));
    } else if (n.rfind("robot/", 0) == 0) {
      M.geom_owner[g] = link_owner.at(n.substr(6, n.rfind('/') - 6));
    } else if (n.rfind("obj/", 0) == 0) {
      const std::size_t s1 = n.find('/', 4), s2 = n.find('/', s1 + 1);
      const int o = std::stoi(n.substr(4, s1 - 4)),
                label = std::stoi(n.substr(s1 + 1, s2 - s1 - 1));
      M.geom_owner[g] = M.object_first_owner[o] + 1 + label;
    }
  }
  for (const RobotJoint& j : robot.joints) {
    const int id = mj_name2id(M.m, mjOBJ_JOINT, j.name.c_str());
    M.arm_qpos.push_back(M.m->jnt_qposadr[id]);
    M.arm_dof.push_back(M.m->jnt_dofadr[id]);
  }
  for (int f = 0; f < M.num_fingers; ++f) {
    const int id = mj_name2id(M.m, mjOBJ_JOINT, ("finger_" + std::to_string(f)).c_str());
    M.finger_qpos.push_back(M.m->jnt_qposadr[id]);
    M.finger_dof.push_back(M.m->jnt_dofadr[id]);
  }
}

MujocoExecutor::~MujocoExecutor() = default;

PhysicsOutcome MujocoExecutor::simulate(const TimedTrajectory& trajectory, const GraspTask& task,
                                        int target_object) {
  validate(trajectory);
  Model& M = *model_;
  const mjModel* m = M.m;
  mjData* d = M.d;
  const RobotModel& robot = scene_.robot;
  if (trajectory.dof() != robot.dof())
    throw InvalidInput("MujocoExecutor: the trajectory has " + std::to_string(trajectory.dof()) +
                       " joints, robot '" + robot.name + "' " + std::to_string(robot.dof()));
  const auto wall0 = std::chrono::steady_clock::now();
  PhysicsOutcome out;

  // Start: the arm at the trajectory's first sample, the hand open to the trajectory's opening.
  mj_resetData(m, d);
  const double opening = trajectory.gripper_opening > 0
                             ? std::min(trajectory.gripper_opening, robot.gripper_opening)
                             : robot.gripper_opening;
  const double finger_open = 0.5 * (robot.gripper_opening - opening);
  const double finger_closed = 0.5 * robot.gripper_opening;
  for (int i = 0; i < robot.dof(); ++i) d->qpos[M.arm_qpos[i]] = trajectory.positions[0][i];
  for (int f = 0; f < M.num_fingers; ++f) d->qpos[M.finger_qpos[f]] = finger_open;
  mj_forward(m, d);

  // The lift: the planned grasp configuration raised by lift_height in small damped
  // least-squares steps of the tool Jacobian (keeping the tool's orientation).
  const std::vector<double> q_grasp = trajectory.positions.back();
  std::vector<std::vector<double>> lift_path{q_grasp};
  {
    const int steps = 50;
    Eigen::Matrix<double, 6, 1> v = Eigen::Matrix<double, 6, 1>::Zero();
    v[2] = options_.lift_height / steps;
    std::vector<double> q = q_grasp;
    for (int s = 0; s < steps; ++s) {
      const Eigen::Matrix<double, 6, Eigen::Dynamic> J = tool_jacobian(robot, q, scene_.X_WB);
      const Eigen::Matrix<double, 6, 6> JJt =
          J * J.transpose() + 1e-6 * Eigen::Matrix<double, 6, 6>::Identity();
      const Eigen::VectorXd dq = J.transpose() * JJt.ldlt().solve(v);
      for (int i = 0; i < robot.dof(); ++i) q[i] += dq[i];
      lift_path.push_back(q);
    }
  }

  // Phase boundaries (simulated time).
  const double T = trajectory.duration();
  const double t_approach = options_.settle_time, t_dwell = t_approach + T,
               t_close = t_dwell + options_.settle_time, t_lift = t_close + options_.close_time,
               t_hold = t_lift + options_.lift_time, t_end = t_hold + options_.hold_time;
  // The final approach: from the waypoint `approach_segments` before the last one.
  double approach_from = T;
  if (!trajectory.waypoint_times.empty() && options_.approach_segments > 0) {
    const int w = int(trajectory.waypoint_times.size()) - 1 - options_.approach_segments;
    approach_from =
        w >= 0 ? trajectory.waypoint_times[std::size_t(w)] - trajectory.times.front() : 0.0;
  }

  std::unique_ptr<MujocoOffscreenRenderer> renderer;
  MujocoCamera camera;
  if (!options_.frames_dir.empty()) {
    // Without EGL (or MuJoCo's renderer on it) the run goes on without frames and says why.
    try {
      renderer =
          std::make_unique<MujocoOffscreenRenderer>(m, options_.frame_width, options_.frame_height);
      std::filesystem::create_directories(options_.frames_dir);
    } catch (const Unavailable& e) {
      out.warnings = std::string("no frames: ") + e.what();
    }
    const Eigen::Vector3d tool = tool_pose(robot, q_grasp, scene_.X_WB).translation();
    camera.lookat = {tool.x(), tool.y(), scene_.table.height + 0.1};
    // From across the table (the robot stands at its near, −y, edge), a little to the side.
    camera.distance = 0.75;
    camera.azimuth_deg = -60;
    camera.elevation_deg = -20;
  }
  double next_frame = 0;

  std::set<std::pair<int, int>> active, now;
  const std::size_t kMaxLog = 2000;
  const auto phase_of = [&](double t) {
    return t < t_approach ? "settle"
           : t < t_dwell  ? "approach"
           : t < t_close  ? "settle"
           : t < t_lift   ? "close"
           : t < t_hold   ? "lift"
                          : "hold";
  };
  std::vector<double> ctrl_q(std::size_t(robot.dof())), qd(std::size_t(robot.dof()));
  std::vector<double> z_at_lift(scene_.objects.size(), 0.0);  // centres of mass as the lift starts
  const int tool_site = mj_name2id(m, mjOBJ_SITE, "tool");
  double tool_z_at_lift = d->site_xpos[3 * tool_site + 2];
  const int target =
      target_object >= 0 && target_object < int(scene_.objects.size()) ? target_object : -1;
  const int steps = int(std::ceil(t_end / options_.timestep));
  for (int step = 0; step <= steps; ++step) {
    const double t = d->time;
    mj_step1(m, d);  // positions, velocities, contacts and the bias forces at t

    // Contacts at t: log onsets; during the motion, any robot contact other than the fingers on
    // the target in the final approach is a collision.
    now.clear();
    for (int c = 0; c < d->ncon; ++c) {
      int a = M.geom_owner[d->contact[c].geom1], b = M.geom_owner[d->contact[c].geom2];
      if (a < 0 || b < 0) continue;
      if (a > b) std::swap(a, b);
      now.insert({a, b});
    }
    for (const auto& [a, b] : now) {
      if (active.count({a, b}) == 0 && out.contacts.size() < kMaxLog)
        out.contacts.push_back({t, phase_of(t), M.owner_name[a], M.owner_name[b]});
      const bool in_motion = t >= t_approach && t < t_close;
      if (!in_motion || !(M.is_robot(a) || M.is_robot(b))) continue;
      const int obj = M.object_of(b);  // b > a, so the object (if any) is b
      const bool finger_on_target = M.is_finger(a) && obj >= 0 && (target < 0 || obj == target) &&
                                    t - t_approach >= approach_from - 1e-9;
      if (finger_on_target) continue;
      out.outcome = "collided";
      out.collision_time_s = t - t_approach;
      out.detail = M.owner_name[a] + " vs " + M.owner_name[b] +
                   " at t = " + seconds_text(out.collision_time_s) + " s of the trajectory";
      break;
    }
    active.swap(now);
    if (!out.outcome.empty()) break;

    if (renderer && t + 1e-9 >= next_frame) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%04d.png", int(out.frames.size()));
      const std::filesystem::path path = options_.frames_dir / name;
      write_png(path, renderer->render(d, camera));
      out.frames.push_back(path);
      next_frame += options_.frame_period;
    }
    if (step == steps) break;

    // References at t.
    std::fill(qd.begin(), qd.end(), 0.0);
    if (t < t_approach) {
      ctrl_q = trajectory.positions.front();
    } else if (t < t_dwell) {
      const TrajectoryPoint p = sample(trajectory, trajectory.times.front() + (t - t_approach));
      ctrl_q = p.position;
      qd = p.velocity;
    } else if (t < t_lift) {
      ctrl_q = q_grasp;
    } else if (t < t_hold) {
      const double s = smoothstep((t - t_lift) / options_.lift_time) * (lift_path.size() - 1);
      const std::size_t k = std::min(std::size_t(s), lift_path.size() - 2);
      for (int i = 0; i < robot.dof(); ++i)
        ctrl_q[i] = lift_path[k][i] + (s - double(k)) * (lift_path[k + 1][i] - lift_path[k][i]);
    } else {
      ctrl_q = lift_path.back();
    }
    if (t < t_lift && t + options_.timestep >= t_lift) {
      for (std::size_t o = 0; o < z_at_lift.size(); ++o)
        z_at_lift[o] = d->xipos[3 * M.object_body[o] + 2];
      tool_z_at_lift = d->site_xpos[3 * tool_site + 2];
    }
    // Servo targets lead by (damping / kp) · q̇_ref, so the damping does not make them lag.
    for (int i = 0; i < robot.dof(); ++i) d->ctrl[i] = ctrl_q[i] + kArmDamping / kArmKp * qd[i];
    // Closing, the servos aim past the closed stop by force / kp, so a finger stopped by the
    // object anywhere in its travel pushes at the force limit (a thin handle too).
    const double finger_target = t < t_lift - options_.close_time
                                     ? finger_open
                                     : finger_closed + options_.finger_force / kFingerKp;
    for (int f = 0; f < M.num_fingers; ++f) d->ctrl[robot.dof() + f] = finger_target;
    // Gravity and Coriolis compensation of the robot, as its controller does.
    for (int i = 0; i < robot.dof(); ++i)
      d->qfrc_applied[M.arm_dof[i]] = d->qfrc_bias[M.arm_dof[i]];
    for (int f = 0; f < M.num_fingers; ++f)
      d->qfrc_applied[M.finger_dof[f]] = d->qfrc_bias[M.finger_dof[f]];
    mj_step2(m, d);
  }
  out.simulated_s = d->time;
  if (out.outcome.empty()) out.hand_rise_m = d->site_xpos[3 * tool_site + 2] - tool_z_at_lift;
  if (d->warning[mjWARN_CNSTRFULL].number > 0 || d->warning[mjWARN_CONTACTFULL].number > 0)
    out.warnings += std::string(out.warnings.empty() ? "" : "; ") +
                    "MuJoCo ran out of room for contacts (njmax/nconmax) " +
                    std::to_string(d->warning[mjWARN_CNSTRFULL].number +
                                   d->warning[mjWARN_CONTACTFULL].number) +
                    " times: some contacts were dropped";

  if (out.outcome.empty()) {
    // The verdict after the hold: what the fingers touch.
    std::vector<std::set<int>> touched(scene_.objects.size());  // finger indices per object
    std::vector<std::set<int>> parts(scene_.objects.size());
    for (const auto& [a, b] : active) {
      const int o = M.object_of(b);
      if (!M.is_finger(a) || o < 0) continue;
      touched[std::size_t(o)].insert(a);
      parts[std::size_t(o)].insert(b - M.object_first_owner[std::size_t(o)] - 1);
    }
    int grasped = -1;
    for (std::size_t o = 0; o < touched.size(); ++o)
      if (!touched[o].empty() &&
          (grasped < 0 || touched[o].size() > touched[std::size_t(grasped)].size()))
        grasped = int(o);
    out.grasped_object = grasped;
    const int judged = grasped >= 0 ? grasped : target;
    if (judged >= 0) {
      const int body = M.object_body[std::size_t(judged)];
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.translation() =
          Eigen::Vector3d(d->xpos[3 * body], d->xpos[3 * body + 1], d->xpos[3 * body + 2]);
      X.linear() = Eigen::Quaterniond(d->xquat[4 * body], d->xquat[4 * body + 1],
                                      d->xquat[4 * body + 2], d->xquat[4 * body + 3])
                       .toRotationMatrix();
      // The body started at body_pos0 unrotated; its motion since then moves the object's frame.
      Eigen::Isometry3d X0 = Eigen::Isometry3d::Identity();
      X0.translation() = Eigen::Vector3d(m->body_pos[3 * body], m->body_pos[3 * body + 1],
                                         m->body_pos[3 * body + 2]);
      out.X_WO_final = X * X0.inverse() * scene_.objects[std::size_t(judged)].X_WO;
    }
    if (grasped < 0) {
      out.outcome = "dropped";
      out.detail =
          "the fingers touch nothing after the " + seconds_text(options_.hold_time) + " s hold";
    } else {
      const PhysicsObject& obj = scene_.objects[std::size_t(grasped)];
      const double z_end = d->xipos[3 * M.object_body[std::size_t(grasped)] + 2];
      const double z0 = z_at_lift[std::size_t(grasped)];
      out.object_rise_m = z_end - z0;
      for (int p : parts[std::size_t(grasped)])
        out.touched_parts.push_back(p >= 0 && p < int(obj.parts.size()) ? obj.parts[std::size_t(p)]
                                                                        : "(no part)");
      // Lifted: off the table and risen by the fraction (a pan held far out on its handle tilts
      // a few degrees in the soft pads, so its centre of mass rises less than the hand).
      bool on_table = false;
      for (const auto& [a, b] : active)
        on_table = on_table || (a == 0 && M.object_of(b) == grasped);
      const bool lifted =
          !on_table && out.object_rise_m >= options_.lifted_fraction * options_.lift_height;
      const bool on_part = obj.category == task.category &&
                           std::find(out.touched_parts.begin(), out.touched_parts.end(),
                                     task.part) != out.touched_parts.end();
      char rise[64];
      std::snprintf(rise, sizeof rise, "%.3f m", out.object_rise_m);
      if (!lifted) {
        out.outcome = "slipped";
        out.detail = "the fingers hold the " + obj.name + " but it rose only " + rise + " of " +
                     num(options_.lift_height) + " m" +
                     (on_table ? " and still touches the table" : "");
      } else if (!on_part) {
        out.outcome = "wrong_part";
        out.detail =
            obj.category != task.category
                ? "lifted the " + obj.name + ", a " + obj.category + ", not a " + task.category
                : "lifted the " + obj.name + " but the fingers do not touch its " + task.part;
      } else {
        out.outcome = "success";
        out.detail = "lifted the " + obj.name + " by its " + task.part + " (" + rise +
                     ") and held it " + seconds_text(options_.hold_time) + " s";
      }
    }
  }
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

ExecutionResult MujocoExecutor::execute(const TimedTrajectory& trajectory, const GraspTask& task,
                                        int target_object) {
  const PhysicsOutcome p = simulate(trajectory, task, target_object);
  ExecutionResult r;
  r.success = p.success();
  if (!r.success) r.failure_cause = p.outcome;
  r.detail = p.detail;
  r.collision_time_s = p.collision_time_s;
  r.grasped_object = p.grasped_object;
  r.files = p.frames;
  return r;
}

}  // namespace partgrasp
