#include "partgrasp/pipeline/grasp/gripper.hpp"

#include <cmath>
#include <sstream>
#include <string>

#include "partgrasp/engine/error.hpp"

namespace partgrasp {

namespace {

void require_positive(double value, const char* field) {
  if (!std::isfinite(value) || value <= 0.0) {
    std::ostringstream message;
    message << "ParallelJawGripper." << field << ": " << value << ", expected a finite value > 0";
    throw InvalidInput(message.str());
  }
}

}  // namespace

void ParallelJawGripper::validate() const {
  require_positive(finger_width, "finger_width");
  require_positive(max_aperture, "max_aperture");
  require_positive(finger_depth, "finger_depth");
  require_positive(finger_height, "finger_height");
  require_positive(palm_width, "palm_width");
  require_positive(palm_height, "palm_height");
  require_positive(palm_depth, "palm_depth");
  if (!std::isfinite(clearance) || clearance < 0.0) {
    std::ostringstream message;
    message << "ParallelJawGripper.clearance: " << clearance << ", expected a finite value >= 0";
    throw InvalidInput(message.str());
  }
  if (palm_width < max_aperture + 2.0 * finger_width - 1e-9) {  // slack for 0.085 + 0.02
    std::ostringstream message;
    message << "ParallelJawGripper.palm_width: " << palm_width
            << ", expected >= max_aperture + 2 finger_width = "
            << max_aperture + 2.0 * finger_width;
    throw InvalidInput(message.str());
  }
}

HandBoxes ParallelJawGripper::boxes(double opening) const {
  if (!std::isfinite(opening) || opening <= 0.0 || opening > max_aperture) {
    std::ostringstream message;
    message << "gripper opening " << opening
            << " m, expected in (0, max_aperture = " << max_aperture << "]";
    throw InvalidInput(message.str());
  }
  const double half_open = 0.5 * opening;
  const double half_depth = 0.5 * finger_depth;
  const double half_height = 0.5 * finger_height;
  HandBoxes hand;
  hand.fingers[0].min_G = {-half_open - finger_width, -half_height, -half_depth};
  hand.fingers[0].max_G = {-half_open, half_height, half_depth};
  hand.fingers[1].min_G = {half_open, -half_height, -half_depth};
  hand.fingers[1].max_G = {half_open + finger_width, half_height, half_depth};
  hand.palm.min_G = {-0.5 * palm_width, -0.5 * palm_height, -half_depth - palm_depth};
  hand.palm.max_G = {0.5 * palm_width, 0.5 * palm_height, -half_depth};
  hand.closing.min_G = {-half_open, -half_height, -half_depth};
  hand.closing.max_G = {half_open, half_height, half_depth};
  return hand;
}

HandRegion ParallelJawGripper::classify(const Eigen::Vector3d& p_G, double opening,
                                        double inflate) const {
  const HandBoxes hand = boxes(opening);
  if (hand.fingers[0].contains(p_G, inflate) || hand.fingers[1].contains(p_G, inflate))
    return HandRegion::finger;
  if (hand.palm.contains(p_G, inflate)) return HandRegion::palm;
  if (hand.closing.contains(p_G)) return HandRegion::closing;
  return HandRegion::outside;
}

}  // namespace partgrasp
