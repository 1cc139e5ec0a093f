#include "partgrasp/pipeline/scan/depth_sensor.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/random.hpp"

namespace partgrasp {
namespace {

[[noreturn]] void invalid(const std::string& field, double value, const std::string& expected) {
  throw InvalidInput("depth sensor: " + field + ": " + std::to_string(value) + ", expected " +
                     expected);
}

void require_non_negative(const std::string& field, double v) {
  if (!std::isfinite(v) || v < 0) invalid(field, v, "a finite number >= 0");
}

}  // namespace

Intrinsics astra_s_intrinsics() {
  Intrinsics K;
  K.width = 640;
  K.height = 480;
  K.fx = K.fy = float(320.0 / std::tan(30.0 * std::numbers::pi / 180.0));
  K.cx = 320.f;
  K.cy = 240.f;
  return K;
}

double DepthSensor::dropout_probability(double cos_incidence) const {
  const double angle_deg =
      std::acos(std::clamp(std::abs(cos_incidence), 0.0, 1.0)) * (180.0 / std::numbers::pi);
  if (angle_deg <= dropout_start_deg) return 0.0;
  if (angle_deg >= dropout_full_deg) return 1.0;
  return (angle_deg - dropout_start_deg) / (dropout_full_deg - dropout_start_deg);
}

void validate(const DepthSensor& s) {
  if (s.K.width <= 0 || s.K.height <= 0)
    throw InvalidInput("depth sensor: K: image size " + std::to_string(s.K.width) + "x" +
                       std::to_string(s.K.height) + ", expected positive");
  if (!std::isfinite(s.K.fx) || !(s.K.fx > 0)) invalid("K.fx", s.K.fx, "a finite number > 0");
  if (!std::isfinite(s.K.fy) || !(s.K.fy > 0)) invalid("K.fy", s.K.fy, "a finite number > 0");
  if (!std::isfinite(s.K.cx)) invalid("K.cx", s.K.cx, "a finite number");
  if (!std::isfinite(s.K.cy)) invalid("K.cy", s.K.cy, "a finite number");
  if (!std::isfinite(s.min_range) || !(s.min_range > 0))
    invalid("min_range", s.min_range, "a finite number > 0 (m)");
  if (!std::isfinite(s.max_range) || !(s.max_range > s.min_range))
    invalid("max_range", s.max_range, "a finite number > min_range (m)");
  require_non_negative("noise_base", s.noise_base);
  require_non_negative("noise_quadratic", s.noise_quadratic);
  if (!std::isfinite(s.noise_z0)) invalid("noise_z0", s.noise_z0, "a finite number");
  require_non_negative("quantum", s.quantum);
  if (!(s.dropout_start_deg >= 0 && s.dropout_start_deg <= 90))
    invalid("dropout_start_deg", s.dropout_start_deg, "degrees in [0, 90]");
  if (!(s.dropout_full_deg >= s.dropout_start_deg && s.dropout_full_deg <= 90))
    invalid("dropout_full_deg", s.dropout_full_deg, "degrees in [dropout_start_deg, 90]");
}

float sense_depth(const DepthSensor& s, float ideal_z, float cos_incidence, std::uint64_t stream) {
  if (!(ideal_z > 0.f) || !std::isfinite(ideal_z)) return 0.f;
  double z = ideal_z;
  if (!s.ideal) {
    SplitMix64 rng(s.seed, stream);
    // Always three draws in this order, whatever the outcome, so each pixel's stream means the
    // same thing whichever branch an earlier parameter choice takes.
    const double u_drop = rng.uniform();
    const double u1 = rng.uniform(), u2 = rng.uniform();
    if (u_drop < s.dropout_probability(cos_incidence)) return 0.f;
    // Box–Muller; 1 - u1 is in (0, 1], so the logarithm is finite.
    const double n = std::sqrt(-2.0 * std::log(1.0 - u1)) * std::cos(2.0 * std::numbers::pi * u2);
    z += s.sigma(z) * n;
    if (s.quantum > 0) z = std::round(z / s.quantum) * s.quantum;
  }
  if (z < s.min_range || z > s.max_range) return 0.f;
  return float(z);
}

}  // namespace partgrasp
