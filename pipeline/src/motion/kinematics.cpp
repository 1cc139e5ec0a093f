#include "partgrasp/pipeline/motion/kinematics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <numbers>
#include <optional>
#include <string>

#include <Eigen/Cholesky>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/random.hpp"
#include "partgrasp/pipeline/motion/ur_kinematics.hpp"

namespace partgrasp {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2 * std::numbers::pi;

void check_q(const RobotModel& robot, std::span<const double> q, const char* fn) {
  if (int(q.size()) != robot.dof()) {
    throw InvalidInput(std::string(fn) + ": robot '" + robot.name + "' has " +
                       std::to_string(robot.dof()) + " joints, got " + std::to_string(q.size()) +
                       " joint values");
  }
  for (std::size_t i = 0; i < q.size(); ++i) {
    if (!std::isfinite(q[i])) {
      throw InvalidInput(std::string(fn) + ": joint '" + robot.joints[i].name +
                         "' value is not finite");
    }
  }
}

Eigen::Isometry3d joint_motion(const RobotJoint& j, double q) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(q, j.axis).toRotationMatrix();
  return X;
}

// The tool pose and, when J is given, the Jacobian; no argument checks (hot loop of the IK).
Eigen::Isometry3d tool_pose_and_jacobian(const RobotModel& robot, const double* q,
                                         const Eigen::Isometry3d& X_WB,
                                         Eigen::Matrix<double, 6, Eigen::Dynamic>* J) {
  const int n = robot.dof();
  // Joint frames before their rotation: origin on the axis, the axis direction unchanged by it.
  Eigen::Isometry3d X_WL = X_WB;
  Eigen::Matrix<double, 3, Eigen::Dynamic> axes_W(3, n), origins_W(3, n);
  for (int i = 0; i < n; ++i) {
    const RobotJoint& joint = robot.joints[i];
    const Eigen::Isometry3d X_WJ = X_WL * joint.X_PJ;
    axes_W.col(i) = X_WJ.linear() * joint.axis;
    origins_W.col(i) = X_WJ.translation();
    X_WL = X_WJ * joint_motion(joint, q[i]);
  }
  const Eigen::Isometry3d X_WT = X_WL * robot.X_LT;
  if (J != nullptr) {
    J->resize(6, n);
    const Eigen::Vector3d p_WT = X_WT.translation();
    for (int i = 0; i < n; ++i) {
      J->block<3, 1>(0, i) = axes_W.col(i).cross(p_WT - origins_W.col(i));
      J->block<3, 1>(3, i) = axes_W.col(i);
    }
  }
  return X_WT;
}

struct Errors {
  double position, orientation;
};
Errors error_norms(const Eigen::Matrix<double, 6, 1>& e) {
  return {e.head<3>().norm(), e.tail<3>().norm()};
}

// Levenberg-Marquardt on the 6-vector pose error, unconstrained (every joint is revolute, so a
// solution outside the limits is only moved by whole turns afterwards or dropped). Returns
// whether q (in place) reached the tolerances; it then takes two more Gauss-Newton steps so that
// solutions reached from different seeds agree to ~1e-12 and deduplicate cleanly.
bool converge(const RobotModel& robot, const Eigen::Isometry3d& X_WB,
              const Eigen::Isometry3d& X_WGoal, const IkOptions& opt, Eigen::VectorXd& q) {
  const int n = robot.dof();
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, n);
  Eigen::Matrix<double, 6, 1> e =
      pose_error(tool_pose_and_jacobian(robot, q.data(), X_WB, &J), X_WGoal);
  double cost = e.squaredNorm();
  double lambda = 1e-3;
  Eigen::VectorXd q_try(n);
  for (int it = 0; it < opt.max_iterations; ++it) {
    const Errors err = error_norms(e);
    if (err.position <= opt.position_tolerance && err.orientation <= opt.orientation_tolerance) {
      for (int polish = 0; polish < 2; ++polish) {
        const Eigen::MatrixXd JtJ = J.transpose() * J;
        const Eigen::VectorXd dq =
            (JtJ + 1e-12 * Eigen::MatrixXd::Identity(n, n)).ldlt().solve(J.transpose() * e);
        q_try = q + dq;
        const Eigen::Matrix<double, 6, 1> e_try =
            pose_error(tool_pose_and_jacobian(robot, q_try.data(), X_WB, &J), X_WGoal);
        if (e_try.squaredNorm() > e.squaredNorm()) {
          tool_pose_and_jacobian(robot, q.data(), X_WB, &J);
          break;
        }
        q = q_try;
        e = e_try;
      }
      return true;
    }
    const Eigen::MatrixXd JtJ = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * e;
    bool accepted = false;
    while (!accepted) {
      Eigen::MatrixXd A = JtJ;
      A.diagonal().array() += lambda;
      const Eigen::VectorXd dq = A.ldlt().solve(g);
      q_try = q + dq;
      Eigen::Matrix<double, 6, Eigen::Dynamic> J_try(6, n);
      const Eigen::Matrix<double, 6, 1> e_try =
          pose_error(tool_pose_and_jacobian(robot, q_try.data(), X_WB, &J_try), X_WGoal);
      const double cost_try = e_try.squaredNorm();
      if (cost_try < cost) {
        q = q_try;
        e = e_try;
        J = J_try;
        cost = cost_try;
        lambda = std::max(lambda * 0.3, 1e-12);
        accepted = true;
      } else {
        lambda *= 10;
        if (lambda > 1e6) return false;  // stuck: a local minimum of the error, not a solution
      }
    }
  }
  const Errors err = error_norms(e);
  return err.position <= opt.position_tolerance && err.orientation <= opt.orientation_tolerance;
}

bool within_limits(const RobotModel& robot, std::span<const double> q) {
  for (std::size_t i = 0; i < q.size(); ++i) {
    if (q[i] < robot.joints[i].lower || q[i] > robot.joints[i].upper) return false;
  }
  return true;
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

void check_options(const IkOptions& o) {
  if (!(o.position_tolerance > 0) || !(o.orientation_tolerance > 0) ||
      !std::isfinite(o.position_tolerance) || !std::isfinite(o.orientation_tolerance)) {
    throw InvalidInput("IkOptions: tolerances must be finite and > 0");
  }
  if (o.min_seeds < 1 || o.max_seeds < o.min_seeds || o.seed_batch < 1 || o.max_iterations < 1) {
    throw InvalidInput(
        "IkOptions: expected 1 <= min_seeds <= max_seeds, seed_batch >= 1, "
        "max_iterations >= 1");
  }
  if (!(o.duplicate_distance > 0)) throw InvalidInput("IkOptions: duplicate_distance must be > 0");
}

// Whether two converged points are one solution: closer than duplicate_distance, or (near a
// singularity, where the solution set is a curve or the error is flat and points from different
// seeds stop up to ~sqrt(tolerance) apart) joined by a short joint-space segment whose interior
// points still nearly reach the goal. Distinct branches are far apart or have a large error in
// between.
bool same_solution_set(const RobotModel& robot, const Eigen::Isometry3d& X_WB,
                       const Eigen::Isometry3d& X_WGoal, const IkOptions& opt,
                       std::span<const double> a, std::span<const double> b) {
  const double d = joint_distance_mod_turns(a, b);
  if (d < opt.duplicate_distance) return true;
  constexpr double kSingularMergeDistance = 0.02;  // rad
  if (d > kSingularMergeDistance) return false;
  const int n = robot.dof();
  std::vector<double> p(n);
  for (double t : {0.25, 0.5, 0.75}) {
    for (int i = 0; i < n; ++i) p[i] = a[i] + t * std::remainder(b[i] - a[i], kTwoPi);
    const Errors err =
        error_norms(pose_error(tool_pose_and_jacobian(robot, p.data(), X_WB, nullptr), X_WGoal));
    if (err.position > 2 * opt.position_tolerance ||
        err.orientation > 2 * opt.orientation_tolerance) {
      return false;
    }
  }
  return true;
}

// Seeds that jump from one solution towards a neighbouring branch of a 6R industrial arm
// (shoulder, elbow and wrist flips of the UR / spherical-wrist families); LM then corrects them.
std::vector<Eigen::VectorXd> flip_seeds(const Eigen::VectorXd& q) {
  std::vector<Eigen::VectorXd> seeds;
  if (q.size() != 6) return seeds;
  Eigen::VectorXd elbow = q;  // mirror the elbow, keep the upper arm + forearm + wrist 1 sum
  elbow[1] = q[1] + q[2];
  elbow[2] = -q[2];
  elbow[3] = q[3] + q[2];
  seeds.push_back(elbow);
  Eigen::VectorXd wrist = q;  // the other wrist: q5 -> -q5 with q4, q6 half a turn on
  wrist[3] = q[3] + kPi;
  wrist[4] = -q[4];
  wrist[5] = q[5] + kPi;
  seeds.push_back(wrist);
  Eigen::VectorXd shoulder = q;  // base half a turn on, arm mirrored in its plane
  shoulder[0] = q[0] + kPi;
  shoulder[1] = kPi - q[1];
  shoulder[2] = -q[2];
  shoulder[3] = kPi - q[3];
  seeds.push_back(shoulder);
  return seeds;
}

}  // namespace

std::vector<Eigen::Isometry3d> link_poses(const RobotModel& robot, std::span<const double> q,
                                          const Eigen::Isometry3d& X_WB) {
  check_q(robot, q, "link_poses");
  std::vector<Eigen::Isometry3d> X_WL;
  X_WL.reserve(robot.links.size());
  X_WL.push_back(X_WB);
  for (int i = 0; i < robot.dof(); ++i) {
    X_WL.push_back(X_WL.back() * robot.joints[i].X_PJ * joint_motion(robot.joints[i], q[i]));
  }
  return X_WL;
}

Eigen::Isometry3d tool_pose(const RobotModel& robot, std::span<const double> q,
                            const Eigen::Isometry3d& X_WB) {
  check_q(robot, q, "tool_pose");
  return tool_pose_and_jacobian(robot, q.data(), X_WB, nullptr);
}

Eigen::Matrix<double, 6, Eigen::Dynamic> tool_jacobian(const RobotModel& robot,
                                                       std::span<const double> q,
                                                       const Eigen::Isometry3d& X_WB) {
  check_q(robot, q, "tool_jacobian");
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, robot.dof());
  tool_pose_and_jacobian(robot, q.data(), X_WB, &J);
  return J;
}

Eigen::Isometry3d top_down_tool_pose(const Eigen::Vector3d& p_W) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = Eigen::Vector3d::UnitX();
  X.linear().col(2) = -Eigen::Vector3d::UnitZ();
  X.linear().col(1) = X.linear().col(2).cross(X.linear().col(0));
  X.translation() = p_W;
  return X;
}

Eigen::Matrix<double, 6, 1> pose_error(const Eigen::Isometry3d& X_WT,
                                       const Eigen::Isometry3d& X_WGoal) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = X_WGoal.translation() - X_WT.translation();
  const Eigen::AngleAxisd aa(Eigen::Matrix3d(X_WGoal.linear() * X_WT.linear().transpose()));
  e.tail<3>() = aa.angle() * aa.axis();
  return e;
}

std::vector<double> wrap_into_limits(const RobotModel& robot, std::span<const double> q) {
  std::vector<double> out(q.begin(), q.end());
  constexpr double kSlack = 1e-9;  // a value a rounding error past a limit is put on it
  for (std::size_t i = 0; i < out.size() && i < robot.joints.size(); ++i) {
    const RobotJoint& j = robot.joints[i];
    const double base = std::remainder(q[i], kTwoPi);  // in [-π, π]
    double best = q[i];
    bool found = false;
    for (int k = -4; k <= 4; ++k) {
      const double v = base + k * kTwoPi;
      if (v < j.lower - kSlack || v > j.upper + kSlack) continue;
      if (!found || std::abs(v) < std::abs(best)) {
        best = v;
        found = true;
      }
    }
    out[i] = found ? std::clamp(best, j.lower, j.upper) : q[i];
  }
  return out;
}

double joint_distance_mod_turns(std::span<const double> q, std::span<const double> r) {
  double d = 0;
  for (std::size_t i = 0; i < q.size() && i < r.size(); ++i) {
    d = std::max(d, std::abs(std::remainder(q[i] - r[i], kTwoPi)));
  }
  return d;
}

namespace {

// The closed-form branches that land in the limits and reach the goal, each once.
std::vector<std::vector<double>> analytic_solutions(const RobotModel& robot, const UrGeometry& ur,
                                                    const Eigen::Isometry3d& X_WGoal,
                                                    const Eigen::Isometry3d& X_WB,
                                                    const IkOptions& options) {
  std::vector<std::vector<double>> solutions;
  for (const std::array<double, 6>& branch : ur_ik_branches(ur, X_WB.inverse() * X_WGoal)) {
    Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(branch.data(), 6);
    const Errors err =
        error_norms(pose_error(tool_pose_and_jacobian(robot, q.data(), X_WB, nullptr), X_WGoal));
    if (err.position > options.position_tolerance ||
        err.orientation > options.orientation_tolerance) {
      // acos/asin clamped at a boundary (a stretched arm, a wrist singularity) can leave a branch
      // a rounding error away; a branch that is really wrong stays wrong and is dropped.
      if (!converge(robot, X_WB, X_WGoal, options, q)) continue;
    }
    std::vector<double> wrapped = wrap_into_limits(robot, std::span<const double>(q.data(), 6));
    if (!within_limits(robot, wrapped)) continue;
    const bool seen = std::any_of(solutions.begin(), solutions.end(), [&](const auto& s) {
      return joint_distance_mod_turns(s, wrapped) < options.duplicate_distance;
    });
    if (!seen) solutions.push_back(std::move(wrapped));
  }
  return solutions;
}

std::vector<std::vector<double>> numeric_solutions(const RobotModel& robot,
                                                   const Eigen::Isometry3d& goal,
                                                   const Eigen::Isometry3d& X_WB,
                                                   const IkOptions& options) {
  const int n = robot.dof();
  std::vector<std::vector<double>> solutions;
  // Every distinct converged point, also those outside the limits (not returned), so that each
  // spawns its flip seeds once.
  struct Converged {
    std::vector<double> q;  // wrapped into the limits where possible
    bool within_limits;
  };
  std::vector<Converged> converged;

  std::deque<Eigen::VectorXd> pending;  // flip seeds of solutions found so far
  bool found_new = false;
  auto try_seed = [&](Eigen::VectorXd q) {
    if (!converge(robot, X_WB, goal, options, q)) return;
    const std::vector<double> wrapped =
        wrap_into_limits(robot, std::span<const double>(q.data(), n));
    // Flips are spawned from every converged point, valid or not: a solution outside the limits
    // still lies next to branches that may be inside.
    for (const Converged& c : converged) {
      if (same_solution_set(robot, X_WB, goal, options, c.q, wrapped)) return;
    }
    converged.push_back({wrapped, within_limits(robot, wrapped)});
    found_new = true;
    for (Eigen::VectorXd& f : flip_seeds(q)) pending.push_back(std::move(f));
  };

  SplitMix64 rng(options.seed, 0x1C);
  int random_used = 0;
  // Each round: a batch of random seeds, then the flips of whatever they found (which may find
  // more), until a batch finds nothing new after min_seeds draws or max_seeds are spent.
  while (true) {
    found_new = false;
    if (random_used >= options.max_seeds) break;
    for (int k = 0; k < options.seed_batch && random_used < options.max_seeds; ++k, ++random_used) {
      Eigen::VectorXd q(n);
      for (int i = 0; i < n; ++i) {
        const RobotJoint& j = robot.joints[i];
        q[i] = rng.uniform(std::max(j.lower, -kPi), std::min(j.upper, kPi));
      }
      try_seed(std::move(q));
    }
    while (!pending.empty()) {
      Eigen::VectorXd q = std::move(pending.front());
      pending.pop_front();
      try_seed(std::move(q));
    }
    if (random_used >= options.min_seeds && !found_new) break;
  }

  for (Converged& c : converged) {
    if (c.within_limits) solutions.push_back(std::move(c.q));
  }
  return solutions;
}

}  // namespace

std::vector<std::vector<double>> solve_ik(const RobotModel& robot,
                                          const Eigen::Isometry3d& X_WT_goal,
                                          const Eigen::Isometry3d& X_WB, const IkOptions& options) {
  check_options(options);
  if (robot.dof() < 1) throw InvalidInput("solve_ik: robot '" + robot.name + "' has no joints");
  if (!X_WT_goal.matrix().allFinite() || !X_WB.matrix().allFinite()) {
    throw InvalidInput("solve_ik: goal or base pose is not finite");
  }
  const int n = robot.dof();
  const std::optional<UrGeometry> ur =
      options.method == IkMethod::numeric ? std::nullopt : ur_geometry(robot);
  if (options.method == IkMethod::analytic && !ur) {
    throw InvalidInput("solve_ik: robot '" + robot.name +
                       "' has no closed-form inverse kinematics (expected a UR-type arm: six "
                       "z-axis joints with DH alpha = pi/2, 0, 0, pi/2, -pi/2); use the numeric "
                       "method");
  }
  std::vector<std::vector<double>> solutions;
  // Quick reject: the goal origin beyond the reach bound cannot be reached by any q.
  const Eigen::Vector3d p_BGoal = X_WB.inverse() * X_WT_goal.translation();
  if ((p_BGoal - reach_centre(robot)).norm() > max_reach(robot) + options.position_tolerance) {
    return solutions;
  }
  // Orthonormalise the goal's rotation so that a slightly non-orthogonal input still has an exact
  // target (pose_error needs a rotation).
  Eigen::Isometry3d goal = X_WT_goal;
  goal.linear() = Eigen::Quaterniond(X_WT_goal.linear()).normalized().toRotationMatrix();
  solutions = ur ? analytic_solutions(robot, *ur, goal, X_WB, options)
                 : numeric_solutions(robot, goal, X_WB, options);

  if (options.all_turn_equivalents) {
    std::vector<std::vector<double>> expanded;
    for (const auto& s : solutions) {
      std::vector<std::vector<double>> partial{{}};
      for (int i = 0; i < n; ++i) {
        std::vector<std::vector<double>> next;
        for (const auto& p : partial) {
          for (int k = -4; k <= 4; ++k) {
            const double v = s[i] + k * kTwoPi;
            if (v < robot.joints[i].lower || v > robot.joints[i].upper) continue;
            next.push_back(p);
            next.back().push_back(v);
          }
        }
        partial = std::move(next);
      }
      for (auto& p : partial) expanded.push_back(std::move(p));
    }
    solutions = std::move(expanded);
  }
  // Lexicographic on angles rounded to 1e-6 rad, so that solutions sharing a joint value (a UR's
  // four solutions per shoulder angle) sort the same whichever seeds found them.
  auto key = [](const std::vector<double>& s) {
    std::vector<long long> k(s.size());
    for (std::size_t i = 0; i < s.size(); ++i) k[i] = std::llround(s[i] * 1e6);
    return k;
  };
  std::sort(solutions.begin(), solutions.end(), [&](const auto& a, const auto& b) {
    const auto ka = key(a), kb = key(b);
    return ka != kb ? ka < kb : a < b;
  });
  return solutions;
}

std::vector<std::vector<double>> solve_ik_or_throw(const RobotModel& robot,
                                                   const Eigen::Isometry3d& X_WT_goal,
                                                   const Eigen::Isometry3d& X_WB,
                                                   const IkOptions& options) {
  auto solutions = solve_ik(robot, X_WT_goal, X_WB, options);
  if (!solutions.empty()) return solutions;
  const Eigen::Vector3d p_BGoal = X_WB.inverse() * X_WT_goal.translation();
  const double distance = (p_BGoal - reach_centre(robot)).norm();
  const double reach = max_reach(robot);
  if (distance > reach + options.position_tolerance) {
    throw NoSolution("robot '" + robot.name + "': tool goal out of reach (distance " +
                     fmt(distance) + " m > max reach " + fmt(reach) + " m from joint '" +
                     robot.joints[0].name + "')");
  }
  throw NoSolution("robot '" + robot.name +
                   "': no joint solution within the limits found for the tool goal (" +
                   "distance " + fmt(distance) + " m from joint '" + robot.joints[0].name +
                   "', max reach " + fmt(reach) + " m)");
}

}  // namespace partgrasp
