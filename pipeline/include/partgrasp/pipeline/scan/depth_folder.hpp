// Recorded (or exported) scans as a folder in the TUM RGB-D benchmark's layout
// (Sturm et al. 2012; docs/scanning.md):
//
//   <dir>/depth/<timestamp>.png   16-bit single-channel PNG, value = depth · depth_scale, 0 = none
//   <dir>/depth.txt               `timestamp filename` per line ('#' comments), filename relative
//                                 to <dir>
//   <dir>/groundtruth.txt         the sensor poses: a pose file (scan_path.hpp), X_WS
//
// Each depth image takes the pose whose timestamp is nearest to its own, which must be within
// max_time_difference (TUM's associate.py default: 0.02 s). The intrinsics are not in the
// folder (TUM gives them per sensor on its web page): the caller passes them.
#pragma once

#include <filesystem>
#include <span>
#include <vector>

#include "partgrasp/engine/camera.hpp"
#include "partgrasp/pipeline/scan/depth_frame.hpp"
#include "partgrasp/pipeline/scan/depth_sensor.hpp"

namespace partgrasp {

inline constexpr double kTumDepthScale = 5000.0;  // TUM RGB-D: 16-bit value 5000 = 1 m

struct DepthFolderOptions {
  double depth_scale = kTumDepthScale;  // PNG units per metre, finite and > 0
  double max_time_difference = 0.02;    // s, finite and >= 0 (read only)
  double first_timestamp = 0.0;         // s, frame i is stamped first + i * period (write only)
  double frame_period = 1.0 / 30.0;     // s, > 0 (write only)
};

// The frames of depth.txt in its order, each with camera {K, X_WS of its associated pose},
// depth in metres (value / depth_scale; 0 stays 0) and no ground truth.
// Throws ParseError naming the file (and line of a text file) for: a missing depth.txt,
// groundtruth.txt or image ("cannot open"); a depth.txt line that is not `timestamp filename`
// or whose timestamp is not a finite number; a bad groundtruth.txt line (parse_pose_text); an
// image that is not a 16-bit single-channel PNG; an image without a pose within
// max_time_difference ("depth.txt line N: depth/x.png: no pose within 0.02 s"). InvalidInput
// for an image whose size is not K's, bad options or intrinsics.
std::vector<DepthFrame> read_depth_folder(const std::filesystem::path& dir,
                                          const Intrinsics& K = astra_s_intrinsics(),
                                          const DepthFolderOptions& options = {});

// Writes frames as such a folder (creating dir and dir/depth; existing files of the same names
// are replaced, others are left alone): frame i stamped first_timestamp + i · frame_period, its
// image "depth/<timestamp with 6 decimals>.png", every file written atomically. Depth is
// rounded to the nearest 1 / depth_scale. Throws InvalidInput naming the frame and pixel for a
// depth that is negative, not finite, or above 65535 / depth_scale, for depth not of one value
// per pixel, and for bad options or poses (pose_text); Error when a file cannot be written.
void write_depth_folder(const std::filesystem::path& dir, std::span<const DepthFrame> frames,
                        const DepthFolderOptions& options = {});

}  // namespace partgrasp
