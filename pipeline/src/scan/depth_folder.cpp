#include "partgrasp/pipeline/scan/depth_folder.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

#include "partgrasp/engine/atomic_file.hpp"
#include "partgrasp/engine/depth_png.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"
#include "partgrasp/pipeline/scan/scan_path.hpp"

namespace partgrasp {
namespace {

void check_options(const DepthFolderOptions& o, const char* who) {
  const std::string w = who;
  if (!std::isfinite(o.depth_scale) || !(o.depth_scale > 0))
    throw InvalidInput(w + ": depth_scale " + std::to_string(o.depth_scale) +
                       ", expected a finite number > 0 (PNG units per metre)");
  if (!std::isfinite(o.max_time_difference) || !(o.max_time_difference >= 0))
    throw InvalidInput(w + ": max_time_difference " + std::to_string(o.max_time_difference) +
                       ", expected a finite number >= 0 (s)");
  if (!std::isfinite(o.first_timestamp))
    throw InvalidInput(w + ": first_timestamp: expected a finite number (s)");
  if (!std::isfinite(o.frame_period) || !(o.frame_period > 0))
    throw InvalidInput(w + ": frame_period " + std::to_string(o.frame_period) +
                       ", expected a finite number > 0 (s)");
}

struct DepthEntry {
  double timestamp;
  std::string file;
  std::int64_t line;
};

std::vector<DepthEntry> parse_depth_list(const std::filesystem::path& path) {
  const std::string text = read_file_bytes(path);
  LineCursor cursor(text, path.string());
  std::vector<DepthEntry> entries;
  std::string_view line;
  while (cursor.next_content(line, '#')) {
    Tokens tokens(line);
    std::string_view stamp, file, extra;
    if (!tokens.next(stamp) || !tokens.next(file) || tokens.next(extra))
      cursor.fail("expected 'timestamp filename'");
    double t = 0;
    if (!parse_number(stamp, t) || !std::isfinite(t))
      cursor.fail("timestamp " + quote_token(stamp) + ", expected a finite number");
    entries.push_back({t, std::string(file), cursor.line_number()});
  }
  return entries;
}

// The index of the pose nearest in time to t (poses sorted by strictly increasing timestamps).
std::size_t nearest_pose(const std::vector<StampedPose>& poses, double t) {
  const auto it = std::lower_bound(poses.begin(), poses.end(), t,
                                   [](const StampedPose& p, double v) { return p.timestamp < v; });
  if (it == poses.begin()) return 0;
  if (it == poses.end()) return poses.size() - 1;
  const std::size_t hi = std::size_t(it - poses.begin());
  return (t - poses[hi - 1].timestamp) <= (poses[hi].timestamp - t) ? hi - 1 : hi;
}

// A TUM timestamp: fixed, microseconds.
std::string stamp_text(double t) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", t);
  return buf;
}

}  // namespace

std::vector<DepthFrame> read_depth_folder(const std::filesystem::path& dir, const Intrinsics& K,
                                          const DepthFolderOptions& options) {
  check_options(options, "read_depth_folder");
  DepthSensor check;
  check.K = K;
  validate(check);  // the intrinsics' part of the sensor checks
  const std::vector<DepthEntry> entries = parse_depth_list(dir / "depth.txt");
  const std::filesystem::path gt_path = dir / "groundtruth.txt";
  const std::vector<StampedPose> poses = read_pose_file(gt_path);

  const std::string list_name = (dir / "depth.txt").string();
  std::vector<DepthFrame> frames;
  frames.reserve(entries.size());
  for (const DepthEntry& e : entries) {
    const std::size_t k = poses.empty() ? 0 : nearest_pose(poses, e.timestamp);
    if (poses.empty() ||
        !(std::abs(poses[k].timestamp - e.timestamp) <= options.max_time_difference))
      throw ParseError(list_name, e.line,
                       e.file + ": no pose in " + gt_path.string() + " within " +
                           shortest_text(options.max_time_difference) + " s of its timestamp " +
                           stamp_text(e.timestamp));
    const std::filesystem::path png = dir / e.file;
    const DepthImage16 img = read_depth_png(png);
    if (img.width != K.width || img.height != K.height)
      throw InvalidInput(png.string() + ": image is " + std::to_string(img.width) + "x" +
                         std::to_string(img.height) + ", expected the intrinsics' " +
                         std::to_string(K.width) + "x" + std::to_string(K.height));
    DepthFrame frame;
    frame.camera.K = K;
    frame.camera.X_WC = poses[k].X_WS.cast<float>();
    frame.depth.resize(img.values.size());
    const double to_metres = 1.0 / options.depth_scale;
    for (std::size_t i = 0; i < img.values.size(); ++i)
      frame.depth[i] = float(double(img.values[i]) * to_metres);
    frames.push_back(std::move(frame));
  }
  return frames;
}

void write_depth_folder(const std::filesystem::path& dir, std::span<const DepthFrame> frames,
                        const DepthFolderOptions& options) {
  check_options(options, "write_depth_folder");
  // Check everything before writing anything, so a bad frame leaves no half-written folder.
  std::vector<Eigen::Isometry3d> poses;
  poses.reserve(frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const DepthFrame& f = frames[i];
    const std::string where = "write_depth_folder: frame " + std::to_string(i);
    if (f.width() <= 0 || f.height() <= 0 || f.depth.size() != f.pixels())
      throw InvalidInput(where + ": depth has " + std::to_string(f.depth.size()) +
                         " values, expected width * height = " + std::to_string(f.pixels()));
    const double max_depth = 65535.0 / options.depth_scale;
    for (std::size_t p = 0; p < f.depth.size(); ++p) {
      const float z = f.depth[p];
      if (!std::isfinite(z) || z < 0 || std::lround(double(z) * options.depth_scale) > 65535)
        throw InvalidInput(where + ": pixel " + std::to_string(p) + " (row " +
                           std::to_string(p / std::size_t(f.width())) + ", col " +
                           std::to_string(p % std::size_t(f.width())) + "): depth " +
                           std::to_string(z) + " m, expected 0 (none) or in (0, " +
                           std::to_string(max_depth) + "] m");
    }
    poses.push_back(f.camera.X_WC.cast<double>());
  }
  const std::vector<StampedPose> stamped =
      stamp_poses(poses, options.first_timestamp, options.frame_period);
  const std::string gt_text = pose_text(stamped);

  std::filesystem::create_directories(dir / "depth");
  std::ostringstream list;
  list << "# depth maps (partgrasp)\n# timestamp filename\n";
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const DepthFrame& f = frames[i];
    const std::string name = "depth/" + stamp_text(stamped[i].timestamp) + ".png";
    DepthImage16 img;
    img.width = f.width();
    img.height = f.height();
    img.values.resize(f.pixels());
    for (std::size_t p = 0; p < f.depth.size(); ++p)
      img.values[p] = std::uint16_t(std::lround(double(f.depth[p]) * options.depth_scale));
    write_depth_png(dir / name, img);
    list << stamp_text(stamped[i].timestamp) << ' ' << name << '\n';
  }
  write_file_atomically(dir / "depth.txt", list.str());
  write_file_atomically(dir / "groundtruth.txt", gt_text);
}

}  // namespace partgrasp
