// URDF → RobotModel through urdfdom. urdfdom reports parse failures through console_bridge's log
// (and returns null), so the parse runs with a handler that collects the messages for the
// ParseError; the handler is process-wide in console_bridge, hence the lock.
#include "partgrasp/pipeline/motion/urdf_robot.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <numbers>
#include <regex>
#include <set>
#include <string>
#include <unordered_map>

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"

namespace partgrasp {

namespace {

constexpr double kTwoPi = 2 * std::numbers::pi;

class CollectingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) errors.push_back(text);
  }
  std::vector<std::string> errors;
};

// Installs the collecting handler for its lifetime (console_bridge keeps one global handler).
class ScopedConsoleCapture {
 public:
  ScopedConsoleCapture() : lock_(mutex()) { console_bridge::useOutputHandler(&handler_); }
  ~ScopedConsoleCapture() { console_bridge::restorePreviousOutputHandler(); }
  ScopedConsoleCapture(const ScopedConsoleCapture&) = delete;
  ScopedConsoleCapture& operator=(const ScopedConsoleCapture&) = delete;
  const std::vector<std::string>& errors() const { return handler_.errors; }

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  std::lock_guard<std::mutex> lock_;
  CollectingHandler handler_;
};

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

Eigen::Isometry3d to_isometry(const urdf::Pose& pose) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  X.linear() =
      Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
          .normalized()
          .toRotationMatrix();
  return X;
}

Eigen::Vector3d to_vector(const urdf::Vector3& v) {
  return {v.x, v.y, v.z};
}

std::string joint_type_name(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE:
      return "revolute";
    case urdf::Joint::CONTINUOUS:
      return "continuous";
    case urdf::Joint::PRISMATIC:
      return "prismatic";
    case urdf::Joint::FLOATING:
      return "floating";
    case urdf::Joint::PLANAR:
      return "planar";
    case urdf::Joint::FIXED:
      return "fixed";
    default:
      return "unknown";
  }
}

class Builder {
 public:
  Builder(const urdf::ModelInterface& model, std::string source, const UrdfLoadOptions& options)
      : model_(model), source_(std::move(source)), options_(options) {}

  RobotModel build() {
    const urdf::LinkConstSharedPtr root = model_.getRoot();
    if (!root) throw InvalidInput(source_ + ": the URDF has no root link");
    const urdf::LinkConstSharedPtr tool = model_.getLink(options_.tool_link);
    if (!tool) {
      std::vector<urdf::LinkSharedPtr> links;
      model_.getLinks(links);
      std::set<std::string> sorted;
      for (const auto& l : links) sorted.insert(l->name);
      throw InvalidInput(source_ + ": tool link '" + options_.tool_link +
                         "' is not a link of the URDF (links: " +
                         join_names({sorted.begin(), sorted.end()}) + ")");
    }
    for (const auto& [name, value] : options_.frozen_joint_positions) {
      if (!model_.getJoint(name)) {
        throw InvalidInput(source_ + ": frozen joint '" + name + "' is not a joint of the URDF");
      }
      if (!std::isfinite(value)) {
        throw InvalidInput(source_ + ": frozen joint '" + name + "': value is not finite");
      }
    }

    // The path root → tool as the joints crossed, in order.
    std::vector<urdf::JointConstSharedPtr> path;
    for (urdf::LinkConstSharedPtr l = tool; l->parent_joint;) {
      // urdfdom accepts a joint whose parent is its own child (or a descendant): a loop the
      // walk to the root would never leave (found by fuzzing, tests/data/fuzz-regressions).
      if (!on_path_.insert(l->name).second)
        throw InvalidInput(source_ + ": link '" + l->name +
                           "' is its own ancestor (the joints form a loop, not a tree)");
      path.push_back(l->parent_joint);
      const urdf::LinkConstSharedPtr parent = model_.getLink(l->parent_joint->parent_link_name);
      if (!parent)
        throw InvalidInput(source_ + ": joint '" + l->parent_joint->name + "': parent link '" +
                           l->parent_joint->parent_link_name + "' is not a link of the URDF");
      l = parent;
    }
    on_path_.insert(root->name);
    std::reverse(path.begin(), path.end());

    robot_.name = model_.getName();
    robot_.gripper_opening = options_.gripper_opening;
    robot_.links.push_back({root->name, {}});
    Eigen::Isometry3d X_CK = Eigen::Isometry3d::Identity();  // current URDF link K in chain link C
    add_link(*root, X_CK);
    for (const urdf::JointConstSharedPtr& joint : path) {
      const urdf::LinkConstSharedPtr child = model_.getLink(joint->child_link_name);
      const Eigen::Isometry3d X_KJ = to_isometry(joint->parent_to_joint_origin_transform);
      if (joint->type == urdf::Joint::FIXED) {
        X_CK = X_CK * X_KJ;
      } else if (joint->type == urdf::Joint::REVOLUTE || joint->type == urdf::Joint::CONTINUOUS) {
        robot_.joints.push_back(make_joint(*joint, X_CK * X_KJ));
        robot_.links.push_back({child->name, {}});
        X_CK = Eigen::Isometry3d::Identity();
      } else {
        throw InvalidInput(source_ + ": joint '" + joint->name + "' is " +
                           joint_type_name(joint->type) + " on the chain from '" + root->name +
                           "' to the tool link '" + options_.tool_link +
                           "', expected revolute, continuous or fixed");
      }
      add_link(*child, X_CK);
    }
    if (robot_.joints.empty()) {
      throw InvalidInput(source_ + ": no revolute joint between the root '" + root->name +
                         "' and the tool link '" + options_.tool_link + "'");
    }
    robot_.X_LT = X_CK * options_.X_KT;
    orient_closing_axes();

    std::vector<std::array<int, 2>> extra;
    for (const auto& [a, b] : options_.allowed_collisions) {
      extra.push_back({chain_index(a), chain_index(b)});
    }
    validate_robot_model(robot_);
    set_default_allowed_collisions(robot_, extra);
    return robot_;
  }

 private:
  // The finger shapes of the last link: those that slide on a frozen prismatic joint along the
  // tool's closing direction x. Each closing axis is turned to point towards the tool's x = 0
  // plane (closing moves a finger inwards); shapes that slide across x (or sit on the plane),
  // and all shapes when the model has no gripper opening, are no fingers and get a zero axis.
  void orient_closing_axes() {
    const Eigen::Isometry3d X_TL = robot_.X_LT.inverse();
    for (std::size_t l = 0; l < robot_.links.size(); ++l)
      for (CollisionShape& s : robot_.links[l].shapes) {
        if (s.closing_axis_L.isZero()) continue;
        const double centre_x = (X_TL * s.X_LS.translation()).x();
        const double axis_x = (X_TL.linear() * s.closing_axis_L).x();
        const bool finger = l + 1 == robot_.links.size() && robot_.gripper_opening > 0 &&
                            std::abs(axis_x) > 0.9 && std::abs(centre_x) > 1e-6;
        if (!finger)
          s.closing_axis_L.setZero();
        else if ((axis_x > 0) == (centre_x > 0))
          s.closing_axis_L = -s.closing_axis_L;
      }
  }

  int chain_index(const std::string& urdf_link) const {
    const auto it = chain_of_.find(urdf_link);
    if (it == chain_of_.end()) {
      throw InvalidInput(source_ + ": allowed collision link '" + urdf_link +
                         "' is not a link of the arm");
    }
    return it->second;
  }

  RobotJoint make_joint(const urdf::Joint& joint, const Eigen::Isometry3d& X_PJ) const {
    const std::string where = source_ + ": joint '" + joint.name + "'";
    RobotJoint j;
    j.name = joint.name;
    j.X_PJ = X_PJ;
    const Eigen::Vector3d axis = to_vector(joint.axis);
    if (!axis.allFinite() || axis.norm() < 1e-12) throw InvalidInput(where + ": axis is zero");
    j.axis = axis.normalized();
    if (!joint.limits) {
      throw InvalidInput(where +
                         ": no <limit>, expected <limit velocity=\"...\"> (and lower, upper"
                         " for a revolute joint)");
    }
    if (joint.type == urdf::Joint::CONTINUOUS) {
      j.lower = -kTwoPi;
      j.upper = kTwoPi;
    } else {
      j.lower = joint.limits->lower;
      j.upper = joint.limits->upper;
      if (!std::isfinite(j.lower) || !std::isfinite(j.upper) || !(j.lower < j.upper)) {
        throw InvalidInput(where + ": <limit lower=\"" + fmt(j.lower) + "\" upper=\"" +
                           fmt(j.upper) + "\">, expected finite lower < upper");
      }
    }
    j.max_velocity = joint.limits->velocity;
    if (!std::isfinite(j.max_velocity) || !(j.max_velocity > 0)) {
      throw InvalidInput(where + ": <limit velocity=\"" + fmt(j.max_velocity) +
                         "\">, expected > 0");
    }
    j.max_acceleration = options_.max_acceleration;
    if (!std::isfinite(j.max_acceleration) || !(j.max_acceleration > 0)) {
      throw InvalidInput(source_ + ": UrdfLoadOptions::max_acceleration " +
                         fmt(j.max_acceleration) + ", expected > 0");
    }
    return j;
  }

  // The motion of a joint off the chain, frozen at its option value or 0 clamped into its limits.
  Eigen::Isometry3d frozen_motion(const urdf::Joint& joint) const {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    if (joint.type == urdf::Joint::FIXED) return X;
    if (joint.type != urdf::Joint::REVOLUTE && joint.type != urdf::Joint::CONTINUOUS &&
        joint.type != urdf::Joint::PRISMATIC) {
      throw InvalidInput(source_ + ": joint '" + joint.name + "' is " +
                         joint_type_name(joint.type) +
                         " off the arm chain, expected fixed, revolute, continuous or prismatic");
    }
    double value = 0;
    if (const auto it = options_.frozen_joint_positions.find(joint.name);
        it != options_.frozen_joint_positions.end()) {
      value = it->second;
    } else if (joint.limits && joint.type != urdf::Joint::CONTINUOUS) {
      value = std::clamp(0.0, std::min(joint.limits->lower, joint.limits->upper),
                         std::max(joint.limits->lower, joint.limits->upper));
    }
    Eigen::Vector3d axis = to_vector(joint.axis);
    if (axis.norm() < 1e-12)
      throw InvalidInput(source_ + ": joint '" + joint.name + "': axis is zero");
    axis.normalize();
    if (joint.type == urdf::Joint::PRISMATIC) {
      X.translation() = value * axis;
    } else {
      X.linear() = Eigen::AngleAxisd(value, axis).toRotationMatrix();
    }
    return X;
  }

  // Adds link K's shapes to the current chain link, K at X_CK, and (recursively) every subtree
  // hanging off K through joints that are not on the root → tool path.
  // `slide_C` is the axis of the frozen prismatic joint K hangs from (through any fixed joints),
  // in the chain link's frame, or zero.
  void add_link(const urdf::Link& link, const Eigen::Isometry3d& X_CK,
                const Eigen::Vector3d& slide_C = Eigen::Vector3d::Zero()) {
    // Every link add_link visits gets its chain link here, so a link met twice is a loop.
    if (!chain_of_.emplace(link.name, int(robot_.links.size()) - 1).second)
      throw InvalidInput(source_ + ": link '" + link.name +
                         "' is reached twice (the joints form a loop, not a tree)");
    RobotLink& chain_link = robot_.links.back();
    for (const urdf::CollisionSharedPtr& c : link.collision_array) {
      if (!c || !c->geometry) continue;
      CollisionShape shape;
      shape.X_LS = X_CK * to_isometry(c->origin);
      switch (c->geometry->type) {
        case urdf::Geometry::BOX: {
          const auto& box = static_cast<const urdf::Box&>(*c->geometry);
          shape.kind = CollisionShape::Kind::box;
          shape.size = to_vector(box.dim);
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto& cyl = static_cast<const urdf::Cylinder&>(*c->geometry);
          shape.kind = CollisionShape::Kind::cylinder;
          shape.size = Eigen::Vector3d(cyl.radius, cyl.radius, cyl.length);
          break;
        }
        case urdf::Geometry::SPHERE: {
          const auto& sphere = static_cast<const urdf::Sphere&>(*c->geometry);
          shape.kind = CollisionShape::Kind::sphere;
          shape.size = Eigen::Vector3d::Constant(sphere.radius);
          break;
        }
        case urdf::Geometry::MESH:
          throw InvalidInput(source_ + ": link '" + link.name +
                             "': mesh collision geometry is not supported; use primitives (box, "
                             "cylinder, sphere)");
        default:
          throw InvalidInput(source_ + ": link '" + link.name +
                             "': unsupported collision geometry; use primitives (box, cylinder, "
                             "sphere)");
      }
      if (!shape.size.allFinite() || !(shape.size.minCoeff() > 0)) {
        throw InvalidInput(source_ + ": link '" + link.name +
                           "': collision geometry with a size <= 0, expected > 0");
      }
      shape.closing_axis_L = slide_C;  // its sign is fixed in build(), once X_LT is known
      chain_link.shapes.push_back(shape);
    }
    for (const urdf::JointSharedPtr& joint : link.child_joints) {
      if (on_path_.count(joint->child_link_name)) continue;  // the chain goes on from here
      const urdf::LinkConstSharedPtr child = model_.getLink(joint->child_link_name);
      const Eigen::Isometry3d X_CJ = X_CK * to_isometry(joint->parent_to_joint_origin_transform);
      const Eigen::Isometry3d motion = frozen_motion(*joint);  // throws for a zero axis
      Eigen::Vector3d slide = slide_C;
      if (joint->type == urdf::Joint::PRISMATIC)
        slide = X_CJ.linear() * to_vector(joint->axis).normalized();
      add_link(*child, X_CJ * motion, slide);
    }
  }

  const urdf::ModelInterface& model_;
  std::string source_;
  const UrdfLoadOptions& options_;
  std::set<std::string> on_path_;
  std::unordered_map<std::string, int> chain_of_;
  RobotModel robot_;
};

// TinyXML (under urdfdom) steps over a whole UTF-8 sequence from its lead byte, so a lead byte
// at the end of the text, or one without its continuation bytes, walks it past the terminating
// NUL and off the buffer (found by fuzzing: tests/data/fuzz-regressions/urdf/). Text that is
// valid UTF-8 without NULs cannot do that, so that is checked first, and anything else is a
// ParseError at its line.
void check_utf8(std::string_view text, const std::string& source) {
  std::int64_t line = 1;
  for (std::size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c == '\n') ++line;
    if (c == 0) throw ParseError(source, line, "a NUL byte; a URDF file is UTF-8 text");
    const std::size_t length = c < 0x80           ? 1
                               : (c >> 5) == 0x6  ? 2
                               : (c >> 4) == 0xe  ? 3
                               : (c >> 3) == 0x1e ? 4
                                                  : 0;
    bool valid = length != 0 && i + length <= text.size();
    for (std::size_t k = 1; valid && k < length; ++k)
      valid = (static_cast<unsigned char>(text[i + k]) & 0xc0) == 0x80;
    if (!valid) {
      char byte[8];
      std::snprintf(byte, sizeof byte, "0x%02x", unsigned(c));
      throw ParseError(source, line,
                       std::string("byte ") + byte +
                           " does not start a complete UTF-8 character; "
                           "a URDF file is UTF-8 text");
    }
    i += length;
  }
}

}  // namespace

RobotModel parse_robot_urdf(std::string_view urdf_text, std::string_view source_name,
                            const UrdfLoadOptions& options) {
  const std::string source(source_name);
  check_utf8(urdf_text, source);
  const std::string text(urdf_text);
  urdf::ModelInterfaceSharedPtr model;
  std::vector<std::string> errors;
  {
    ScopedConsoleCapture capture;
    try {
      model = urdf::parseURDF(text);
    } catch (const std::exception& e) {
      errors.push_back(e.what());
    }
    errors.insert(errors.end(), capture.errors().begin(), capture.errors().end());
  }
  if (!model) {
    // Not well-formed XML: say where. urdfdom parses with TinyXML but drops the position, so a
    // refused file is parsed once more with TinyXML alone (only then: a good file is parsed
    // once).
    TiXmlDocument xml;
    xml.Parse(text.c_str());
    if (xml.Error()) {
      const int row = std::max(xml.ErrorRow(), 0);  // 0: TinyXML does not know where
      throw ParseError(source, row,
                       (row > 0 ? "column " + std::to_string(xml.ErrorCol()) + ": " : "") +
                           "not a valid URDF (not well-formed XML): " + xml.ErrorDesc());
    }
    // urdfdom refuses a revolute or prismatic joint without <limit> itself; say so as the
    // invalid value it is, naming the joint.
    static const std::regex kNoLimit(
        R"(Joint \[([^\]]*)\] is of type (\w+) but it does not specify limits)");
    for (const std::string& e : errors) {
      std::smatch m;
      if (std::regex_search(e, m, kNoLimit)) {
        std::string type = m[2].str();
        for (char& c : type) c = char(std::tolower(static_cast<unsigned char>(c)));
        throw InvalidInput(source + ": joint '" + m[1].str() + "': " + type +
                           " joint without <limit>, expected <limit lower=\"...\" upper=\"...\" "
                           "velocity=\"...\">");
      }
    }
    std::string reason;
    for (const std::string& e : errors) reason += (reason.empty() ? "" : "; ") + e;
    if (reason.empty()) reason = "urdfdom gave no reason (its log level may be off)";
    throw ParseError(source, 0, "not a valid URDF: " + reason);
  }
  // A link listed among its own children (a loop urdfdom lets through, refused by the Builder)
  // holds itself through a shared_ptr: empty every child list when done, so the model is freed.
  struct BreakCycles {
    urdf::ModelInterface& m;
    ~BreakCycles() {
      for (auto& [name, link] : m.links_) {
        link->child_links.clear();
        link->child_joints.clear();
      }
    }
  } break_cycles{*model};
  return Builder(*model, source, options).build();
}

RobotModel load_robot_urdf(const std::filesystem::path& path, const UrdfLoadOptions& options) {
  const std::string text = read_file_bytes(path);
  return parse_robot_urdf(text, path.string(), options);
}

}  // namespace partgrasp
