// The depth sensor model of the simulated scan: what a structured-light camera (Orbbec Astra S,
// Kinect v1) reports for a surface at a given depth and angle. Conventions: docs/scanning.md.
//
// Per pixel with an ideal depth z (metres along the sensor's z axis) and incidence angle θ
// (between the pixel's ray and the surface normal):
//  1. dropout: no return with probability p(θ), rising linearly from 0 at dropout_start_deg to
//     1 at dropout_full_deg (structured light does not come back from grazing surfaces);
//  2. noise: z + σ(z) n, n standard normal, σ(z) = noise_base + noise_quadratic (z − noise_z0)²
//     (axial noise of Nguyen, Izadi, Lovell 2012, "Modeling Kinect sensor noise", eq. 2 fitted
//     for θ < 60°);
//  3. quantisation to multiples of `quantum`;
//  4. range: a result outside [min_range, max_range] is no return.
// "No return" is depth 0, as in 16-bit depth files. The draws of pixel p of frame f come from
// SplitMix64(seed, f * W * H + p) alone, so a frame is the same on any thread count.
#pragma once

#include <cstddef>
#include <cstdint>

#include "partgrasp/engine/camera.hpp"

namespace partgrasp {

// 640 x 480, 60° horizontal field of view: fx = fy = 320 / tan 30° ≈ 554.26 px, principal point
// at the image centre (320, 240) in the engine's convention (pixel centres at c + 0.5).
Intrinsics astra_s_intrinsics();

struct DepthSensor {
  Intrinsics K = astra_s_intrinsics();
  double min_range = 0.35;          // m, along the sensor's z axis
  double max_range = 2.0;           // m
  double noise_base = 0.0012;       // σ at z = noise_z0, m
  double noise_quadratic = 0.0019;  // 1/m: σ grows by this times (z − noise_z0)²
  double noise_z0 = 0.4;            // m
  double dropout_start_deg = 70.0;  // incidence angle where dropout starts, degrees
  double dropout_full_deg = 85.0;   // incidence angle from which nothing returns
  double quantum = 0.001;           // depth step, m; 0 = none
  std::uint64_t seed = 0;
  // No noise, no dropout, no quantisation: the range-limited true depth (for tests, ground truth).
  bool ideal = false;

  // σ(z), m.
  double sigma(double z) const {
    return noise_base + noise_quadratic * (z - noise_z0) * (z - noise_z0);
  }
  // The dropout probability at an incidence angle given by its cosine (|cos|, 0 = grazing).
  double dropout_probability(double cos_incidence) const;
};

// Throws InvalidInput naming the field: a bad image size or non-finite / non-positive focal
// length; a non-finite or non-positive range, or min_range >= max_range; negative or non-finite
// noise parameters or quantum; dropout angles outside [0, 90] or start > full.
void validate(const DepthSensor& sensor);

// The sensor's depth for one pixel: `ideal_z` the true depth (m, +inf or <= 0 when nothing is
// hit), `cos_incidence` |cos θ| of the angle between ray and normal, `stream` the pixel's
// stream number (frame * W * H + pixel). Returns metres, 0 for no return. The sensor is assumed
// valid (validate() once per scan, not per pixel).
float sense_depth(const DepthSensor& sensor, float ideal_z, float cos_incidence,
                  std::uint64_t stream);

}  // namespace partgrasp
