// Joint-space planning with OMPL (paper.md §III step 6). See motion_planner.hpp.
#include "partgrasp/pipeline/motion/motion_planner.hpp"

#include <chrono>
#include <cmath>
#include <memory>
#include <sstream>

#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/stopwatch.hpp"

namespace partgrasp {

namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;

// Silences OMPL for the scope and restores the level the caller had.
class OmplLogScope {
 public:
  explicit OmplLogScope(bool keep) : previous_(ompl::msg::getLogLevel()) {
    if (!keep) ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  }
  ~OmplLogScope() { ompl::msg::setLogLevel(previous_); }
  OmplLogScope(const OmplLogScope&) = delete;
  OmplLogScope& operator=(const OmplLogScope&) = delete;

 private:
  ompl::msg::LogLevel previous_;
};

void check_configuration(std::span<const double> q, std::size_t dof, const std::string& what) {
  if (q.size() != dof)
    throw InvalidInput("plan_motion: " + what + " has " + std::to_string(q.size()) +
                       " values, expected " + std::to_string(dof));
  for (std::size_t j = 0; j < dof; ++j)
    if (!std::isfinite(q[j]))
      throw InvalidInput("plan_motion: " + what + " joint " + std::to_string(j) + " is not finite");
}

// "" when q is within the limits, else which joint is out.
std::string limit_violation(const RobotModel& robot, std::span<const double> q) {
  for (int j = 0; j < robot.dof(); ++j) {
    const RobotJoint& joint = robot.joints[j];
    if (q[j] < joint.lower || q[j] > joint.upper) {
      std::ostringstream s;
      s << "joint " << j << " (" << joint.name << ") = " << q[j] << " rad, limits [" << joint.lower
        << ", " << joint.upper << "]";
      return s.str();
    }
  }
  return {};
}

std::vector<double> values_of(const ob::State* state, std::size_t dof) {
  const auto* s = state->as<ob::RealVectorStateSpace::StateType>();
  return std::vector<double>(s->values, s->values + dof);
}

void check_options(const PlannerOptions& o) {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  if (o.planner != "rrtconnect" && o.planner != "rrt")
    throw InvalidInput("plan_motion: planner '" + o.planner +
                       "', expected \"rrtconnect\" or \"rrt\"");
  if (!positive(o.time_limit))
    throw InvalidInput("plan_motion: time_limit " + std::to_string(o.time_limit) +
                       " s, expected > 0");
  if (!positive(o.max_joint_step))
    throw InvalidInput("plan_motion: max_joint_step " + std::to_string(o.max_joint_step) +
                       " rad, expected > 0");
  if (!positive(o.max_joint_step_recheck))
    throw InvalidInput("plan_motion: max_joint_step_recheck " +
                       std::to_string(o.max_joint_step_recheck) + " rad, expected > 0");
  if (o.seed == 0)
    throw InvalidInput("plan_motion: seed 0, expected > 0 (OMPL reads 0 as unseeded)");
  if (!std::isfinite(o.range) || o.range < 0)
    throw InvalidInput("plan_motion: range " + std::to_string(o.range) + " rad, expected >= 0");
}

std::string format_seconds(double s) {
  std::ostringstream out;
  out << s;
  return out.str();
}

}  // namespace

const char* to_string(PlanStatus status) {
  switch (status) {
    case PlanStatus::solved:
      return "solved";
    case PlanStatus::start_outside_limits:
      return "start_outside_limits";
    case PlanStatus::start_in_collision:
      return "start_in_collision";
    case PlanStatus::goal_outside_limits:
      return "goal_outside_limits";
    case PlanStatus::goal_in_collision:
      return "goal_in_collision";
    case PlanStatus::no_path:
      return "no_path";
    case PlanStatus::path_rejected:
      return "path_rejected";
  }
  return "unknown";
}

PlanResult plan_motion(const CollisionWorld& world, std::span<const double> start,
                       std::span<const std::vector<double>> goals, const PlannerOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  check_options(options);
  const RobotModel& robot = world.robot();  // throws without a robot
  const std::size_t dof = std::size_t(robot.dof());
  if (dof == 0) throw InvalidInput("plan_motion: robot '" + robot.name + "' has no joints");
  check_configuration(start, dof, "start");
  if (goals.empty())
    throw InvalidInput("plan_motion: no goal configurations, expected at least one");
  for (std::size_t g = 0; g < goals.size(); ++g)
    check_configuration(goals[g], dof, "goal " + std::to_string(g));

  const std::uint64_t checks_before = world.check_count();
  PlanResult result;
  const auto finish = [&](PlanStatus status, std::string reason) {
    result.status = status;
    result.reason = std::move(reason);
    result.planning_seconds = seconds_since(t0);
    result.collision_checks = world.check_count() - checks_before;
    return result;
  };

  // Start and goals first, so that the reason names what is wrong (OMPL only says "invalid").
  if (std::string v = limit_violation(robot, start); !v.empty())
    return finish(PlanStatus::start_outside_limits, "start outside joint limits: " + v);
  if (auto c = world.first_contact(start, options.filter))
    return finish(PlanStatus::start_in_collision, "start in collision: " + c->description);
  std::vector<int> usable_goals;
  std::string first_limit_problem, first_collision;
  for (std::size_t g = 0; g < goals.size(); ++g) {
    if (std::string v = limit_violation(robot, goals[g]); !v.empty()) {
      if (first_limit_problem.empty()) first_limit_problem = "goal " + std::to_string(g) + ": " + v;
      continue;
    }
    if (auto c = world.first_contact(goals[g], options.filter)) {
      if (first_collision.empty())
        first_collision = "goal " + std::to_string(g) + ": " + c->description;
      continue;
    }
    usable_goals.push_back(int(g));
  }
  if (usable_goals.empty()) {
    if (!first_collision.empty())
      return finish(PlanStatus::goal_in_collision, "goal in collision: " + first_collision);
    return finish(PlanStatus::goal_outside_limits,
                  "goal outside joint limits: " + first_limit_problem);
  }

  const OmplLogScope log_scope(options.ompl_log);
  // Before any OMPL object that owns an RNG exists (samplers, planner, simplifier).
  ompl::RNG::setSeed(options.seed);

  auto space = std::make_shared<ob::RealVectorStateSpace>(unsigned(dof));
  ob::RealVectorBounds bounds{unsigned(dof)};
  for (std::size_t j = 0; j < dof; ++j) {
    bounds.setLow(unsigned(j), robot.joints[j].lower);
    bounds.setHigh(unsigned(j), robot.joints[j].upper);
  }
  space->setBounds(bounds);

  og::SimpleSetup setup(space);
  const ob::SpaceInformationPtr& si = setup.getSpaceInformation();
  const CollisionFilter filter = options.filter;
  setup.setStateValidityChecker([&world, filter, dof, &si](const ob::State* state) {
    if (!si->satisfiesBounds(state)) return false;
    const auto* s = state->as<ob::RealVectorStateSpace::StateType>();
    return !world.in_collision(std::span<const double>(s->values, dof), filter);
  });
  // The L2 length of a checked step is at most max_joint_step, so every joint moves at most that.
  const double extent = space->getMaximumExtent();
  si->setStateValidityCheckingResolution(extent > 0 ? std::min(1.0, options.max_joint_step / extent)
                                                    : 1.0);

  ob::ScopedState<> start_state(space);
  for (std::size_t j = 0; j < dof; ++j) start_state[j] = start[j];
  setup.setStartState(start_state);
  auto goal = std::make_shared<ob::GoalStates>(si);
  for (const int g : usable_goals) {
    ob::ScopedState<> s(space);
    for (std::size_t j = 0; j < dof; ++j) s[j] = goals[g][j];
    goal->addState(s);
  }
  setup.setGoal(goal);

  if (options.planner == "rrt") {
    auto planner = std::make_shared<og::RRT>(si);
    if (options.range > 0) planner->setRange(options.range);
    setup.setPlanner(planner);
  } else {
    auto planner = std::make_shared<og::RRTConnect>(si);
    if (options.range > 0) planner->setRange(options.range);
    setup.setPlanner(planner);
  }
  setup.setup();

  const ob::PlannerStatus status = setup.solve(options.time_limit);
  if (status != ob::PlannerStatus::EXACT_SOLUTION)
    return finish(PlanStatus::no_path, "no path within " + format_seconds(options.time_limit) +
                                           " s (" + status.asString() + ")");

  og::PathGeometric& raw = setup.getSolutionPath();
  std::vector<std::vector<double>> unsimplified;
  for (std::size_t i = 0; i < raw.getStateCount(); ++i)
    unsimplified.push_back(values_of(raw.getState(i), dof));

  std::vector<std::vector<double>> waypoints = unsimplified;
  if (options.simplify) {
    og::PathGeometric simplified(raw);
    // No goal given: the simplifier keeps the path's end state (it would otherwise sample the
    // goal set for a "better" goal, which adds nothing between IK solutions of one pose).
    og::PathSimplifier simplifier(si);
    // To convergence, not to a deadline: a clock would make the result depend on the machine.
    simplifier.simplifyMax(simplified);
    waypoints.clear();
    for (std::size_t i = 0; i < simplified.getStateCount(); ++i)
      waypoints.push_back(values_of(simplified.getState(i), dof));
  }

  // The independent recheck; if the simplified path fails it, the planner's own path may pass.
  auto collision = check_path(world, waypoints, options.max_joint_step_recheck, filter);
  if (collision && options.simplify) {
    waypoints = unsimplified;
    collision = check_path(world, waypoints, options.max_joint_step_recheck, filter);
  }
  if (collision) {
    std::ostringstream s;
    s << "path rejected: segment " << collision->segment << " collides at the "
      << options.max_joint_step_recheck << " rad recheck: " << collision->contact.description;
    return finish(PlanStatus::path_rejected, s.str());
  }

  // Which goal the path ends on (OMPL's GoalStates stores copies in the order added).
  const std::vector<double>& last = waypoints.back();
  double best = INFINITY;
  for (const int g : usable_goals) {
    double d = 0;
    for (std::size_t j = 0; j < dof; ++j) d = std::max(d, std::abs(goals[g][j] - last[j]));
    if (d < best) {
      best = d;
      result.goal_index = g;
    }
  }
  result.path.waypoints = std::move(waypoints);
  return finish(PlanStatus::solved, "");
}

JointPath plan_joint_path(const CollisionWorld& world, std::span<const double> start,
                          std::span<const double> goal, const PlannerOptions& options) {
  const std::vector<std::vector<double>> goals{std::vector<double>(goal.begin(), goal.end())};
  PlanResult r = plan_motion(world, start, goals, options);
  if (!r.solved()) throw NoSolution("plan_joint_path: " + r.reason);
  return std::move(r.path);
}

}  // namespace partgrasp
