// Physics-checked execution (docs/physics.md): MujocoExecutor plays the planned trajectory in
// MuJoCo, closes the gripper to a force limit, lifts 10 cm, holds 2 s, and says whether the
// object really came up, held by the task's part.
//
// The model (physics_mjcf) is built from the scene: the table as a static box (the objects rest
// on a plane at its top); the arm from its RobotModel (the URDF's chain: one body per link, hinge
// joints with position servos, the link shapes as geoms); the gripper's fingers as bodies on
// slide joints with force-limited position servos and rubber-like friction; each object as a
// free body of part-labelled convex pieces, so every contact names the part it touches: a
// generated object's own pieces (make_synth_member), with mass and inertia from its closed mesh,
// or for a mesh from a file decompose_into_boxes of it, with mass and inertia from those boxes.
//
// Outcomes:
//   success     the object rose with the hand and is held after the hold, and the fingers touch
//               the task's part of an object of the task's category;
//   wrong_part  held and lifted, but the fingers touch no box of that part (or the object is of
//               another category);
//   slipped     the fingers still touch the object after the hold, but it did not come up with
//               the hand (it still touches the table, or rose less than half the lift: it slid
//               or turned in the fingers);
//   dropped     the fingers touch nothing after the hold (closed on air, or lost the object);
//   collided    during the motion the arm touched the table, an object, or itself, or a finger
//               touched something before the final approach (the contact log says what, when).
//
// Frames and units: W (world, z up), metres, seconds, kg, N.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "partgrasp/engine/convex_piece.hpp"
#include "partgrasp/engine/tri_mesh.hpp"
#include "partgrasp/pipeline/execution/box_decomposition.hpp"
#include "partgrasp/pipeline/execution/executor.hpp"
#include "partgrasp/pipeline/motion/robot_model.hpp"
#include "partgrasp/pipeline/synth/scene.hpp"

namespace partgrasp {

// One movable object: its mesh in W with face labels indexing `parts`, and its convex pieces in
// W when it has its own (a generated object's family pieces); otherwise the model decomposes the
// mesh into boxes.
struct PhysicsObject {
  std::string name;
  std::string category;
  std::vector<std::string> parts;
  TriMesh mesh;
  std::vector<ConvexPiece> pieces;
  // Where the object's own frame O is at the start (the scene's X_WO; identity for a mesh given
  // in W): PhysicsOutcome::X_WO_final is where the run moved it.
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
};

struct PhysicsScene {
  Table table;
  std::vector<PhysicsObject> objects;
  RobotModel robot;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
};

// The scene's objects (scene_object_mesh, in W; a family object's pieces from
// make_synth_member) and table, with the robot at X_WB.
PhysicsScene make_physics_scene(const Scene& scene, const std::filesystem::path& scene_dir,
                                const RobotModel& robot, const Eigen::Isometry3d& X_WB);

struct MujocoOptions {
  double timestep = 0.002;       // s
  double object_density = 700;   // kg/m³, solid (a mug comes out ~0.15–0.25 kg)
  double finger_force = 40;      // N, each finger's force limit when closing
  double finger_friction = 1.0;  // sliding friction of the finger pads (rubber)
  double object_friction = 0.6;  // objects and table
  double lift_height = 0.10;     // m
  double lift_time = 1.5;        // s
  double hold_time = 2.0;        // s
  double close_time = 0.8;       // s, the fingers' closing
  double settle_time = 0.3;      // s, before the motion and after it
  // Lifted means off the table, its centre of mass risen at least this fraction of lift_height.
  double lifted_fraction = 0.5;
  // The last `approach_segments` waypoint segments may let the fingers touch the target object
  // (as SimulatedExecutorOptions::approach_segments).
  int approach_segments = 1;
  // Objects with their own pieces (generated ones) are built from them, with mass and inertia
  // from their closed mesh; false builds every object from voxel boxes (for comparison).
  bool family_pieces = true;
  BoxDecompositionOptions boxes;
  // Contacts between two objects. Off by default: MuJoCo 2.2 has no mid-phase, so two objects
  // whose bounding spheres overlap (a hammer beside a cup) cost one test per pair of their boxes
  // per step, and the scenes' objects stand apart (they touch only when the gripper pushes
  // one into another). Objects always collide with the table and the robot.
  bool object_object_contacts = false;
  // Offscreen frames of the run (MuJoCo's renderer over EGL), written as frame_NNNN.png into
  // frames_dir every frame_period seconds of simulated time; empty: no frames. Without EGL the
  // run goes on without frames (PhysicsOutcome::warnings says why).
  std::filesystem::path frames_dir;
  double frame_period = 0.1;
  int frame_width = 640, frame_height = 480;
};

struct ContactEvent {
  double time_s = 0;
  std::string phase;  // settle, approach, close, lift, hold
  std::string a, b;   // "robot/wrist_3_link", "robot/finger_0", "table", "mug_1/handle"
};

struct PhysicsOutcome {
  std::string outcome;  // success, wrong_part, slipped, dropped, collided
  std::string detail;   // a sentence for people
  double collision_time_s = -1;
  int grasped_object = -1;                 // index into PhysicsScene::objects, -1 none
  std::vector<std::string> touched_parts;  // parts of it the fingers touch at the end
  double object_rise_m = 0;                // its centre of mass, end of hold − before lift
  double hand_rise_m = 0;  // the tool frame's, likewise (lift_height when the arm tracks)
  // The grasped object's (or the target's) frame O at the end: PhysicsObject::X_WO moved as the
  // object moved; equal to it when the object did not move.
  Eigen::Isometry3d X_WO_final = Eigen::Isometry3d::Identity();
  std::vector<ContactEvent> contacts;  // contact onsets, in time order (capped)
  double simulated_s = 0, wall_s = 0;  // simulated time and the seconds it took
  // "" or what went wrong without failing the run: MuJoCo dropped contacts for lack of room, or
  // frames were asked for but EGL is unavailable ("no frames: <why>").
  std::string warnings;
  std::vector<std::filesystem::path> frames;  // PNG frames written
  bool success() const { return outcome == "success"; }
};

// The MJCF text of the model MujocoExecutor compiles (the hand as modelled, open), for inspection
// with MuJoCo's own tools. Geom names say what each is: "table", "robot/<link>/<shape>",
// "robot/finger_<k>", "obj/<object index>/<part label>/<box>". Throws InvalidInput for a robot
// without finger shapes (collision shapes with a closing axis) or an invalid robot model.
std::string physics_mjcf(const PhysicsScene& scene, const MujocoOptions& options = {});

class MujocoExecutor : public Executor {
 public:
  // Compiles the model; throws InvalidInput for a robot without finger shapes (closing axes),
  // Error with MuJoCo's message when the model does not compile.
  explicit MujocoExecutor(PhysicsScene scene, MujocoOptions options = {});
  ~MujocoExecutor() override;

  // Plays `trajectory` (its last sample is the grasp pose) for `task`. `target_object` indexes
  // the scene's objects (-1: any object may touch the fingers during the final approach).
  // Each run starts from the scene's initial state; one executor runs one simulation at a time
  // (it owns one mjData), separate executors may run in parallel. Throws InvalidInput for a
  // trajectory that validate() refuses or whose joints are not the robot's.
  PhysicsOutcome simulate(const TimedTrajectory& trajectory, const GraspTask& task,
                          int target_object);
  // simulate(), as an ExecutionResult: failure_cause is the outcome unless it is success.
  ExecutionResult execute(const TimedTrajectory& trajectory, const GraspTask& task,
                          int target_object) override;

  const PhysicsScene& scene() const { return scene_; }

 private:
  struct Model;
  PhysicsScene scene_;
  MujocoOptions options_;
  std::unique_ptr<Model> model_;
};

}  // namespace partgrasp
