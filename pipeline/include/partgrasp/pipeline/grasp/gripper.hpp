// ParallelJawGripper: the hand that grasp generation places (paper.md §III-E, step 6), as boxes.
//
// Gripper frame G (docs/grasping.md §1):
//   origin  the centre of the closing region: midway between the inner faces of the two
//           fingers (x = 0), mid finger height (y = 0) and mid finger depth (z = 0), so the
//           fingertips lie on z = +finger_depth / 2 and the palm's front face on
//           z = -finger_depth / 2;
//   z       the approach direction, from the palm towards the object;
//   x       the closing direction (the fingers move along ±x);
//   y       z × x (across the fingers' thickness).
// All lengths in metres. The hand is symmetric under a half turn about z, so X_WG and X_WG
// rotated by π about z describe the same grasp.
#pragma once

#include <Eigen/Core>

namespace partgrasp {

// An axis-aligned box in the gripper frame, min_G <= max_G on every axis.
struct GripperBox {
  Eigen::Vector3d min_G = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_G = Eigen::Vector3d::Zero();

  // Whether p_G lies in the box grown by `inflate` metres on every side (closed box).
  bool contains(const Eigen::Vector3d& p_G, double inflate = 0.0) const {
    return (p_G.array() >= min_G.array() - inflate).all() &&
           (p_G.array() <= max_G.array() + inflate).all();
  }
};

// The hand's volumes for one opening (the distance between the fingers' inner faces).
struct HandBoxes {
  GripperBox fingers[2];  // [0] at -x, [1] at +x
  GripperBox palm;        // behind the fingers, z < -finger_depth / 2
  GripperBox closing;     // between the fingers: what the fingers squeeze when they close
};

// Where a gripper-frame point lies relative to the hand.
enum class HandRegion { outside, closing, finger, palm };

struct ParallelJawGripper {
  double finger_width = 0.01;   // along x, each finger
  double max_aperture = 0.085;  // largest distance between the fingers' inner faces
  double finger_depth = 0.06;   // finger length along the approach axis z
  double finger_height = 0.02;  // finger thickness along y
  // The palm (the gripper body behind the fingers). Its default width covers both fingers at
  // full aperture (0.085 + 2 · 0.01), so a point never slips between a finger and the palm.
  double palm_width = 0.105;  // along x
  double palm_height = 0.03;  // along y
  double palm_depth = 0.02;   // along z, behind z = -finger_depth / 2
  // Safety margin: grasp generation grows the finger and palm boxes by it for collision tests
  // and requires the grasped width to be <= opening - 2 · clearance.
  double clearance = 0.002;

  // Throws InvalidInput naming the first field that is not finite and > 0 (clearance >= 0),
  // or a palm narrower than max_aperture + 2 · finger_width.
  void validate() const;

  // The boxes of the hand opened to `opening` metres (fingers' inner faces at x = ±opening/2).
  // Throws InvalidInput for an opening outside (0, max_aperture].
  HandBoxes boxes(double opening) const;

  // Which volume of the hand opened to `opening` holds p_G, with the finger and palm boxes grown
  // by `inflate` (a surfel radius, the clearance): finger or palm first, then the closing
  // region (not grown), else outside. Throws like boxes().
  HandRegion classify(const Eigen::Vector3d& p_G, double opening, double inflate = 0.0) const;
};

}  // namespace partgrasp
