// Depth folders in the TUM RGB-D layout: write -> read round trips, TUM's association rule, and
// every malformed input with its message.
#include "partgrasp/pipeline/scan/depth_folder.hpp"

#include <cmath>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "partgrasp/engine/depth_png.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"
#include "partgrasp/engine/image_io.hpp"
#include "partgrasp/pipeline/scan/scan_path.hpp"
#include "partgrasp/pipeline/scan/scan_simulator.hpp"
#include "partgrasp/pipeline/synth/scene_composer.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

Intrinsics small_K() {
  Intrinsics K;
  K.width = 64;
  K.height = 48;
  K.fx = K.fy = 55.4f;
  K.cx = 32;
  K.cy = 24;
  return K;
}

std::vector<DepthFrame> simulated_frames() {
  ComposeOptions options;
  options.object_count = 2;
  options.seed = 2;
  const Scene scene = compose_scene(options);
  DepthSensor s;
  s.K = small_K();
  s.seed = 9;
  return simulate_scene_scan(scene, ".", s, 0.25);
}

template <class E, class F>
void expect_error(F&& f, const std::vector<std::string>& parts) {
  try {
    f();
    FAIL() << "expected an error containing '" << parts.front() << "'";
  } catch (const E& e) {
    for (const auto& part : parts)
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

TEST(DepthPng, RoundTripAndWrongKinds) {
  test::TempDir dir;
  DepthImage16 img;
  img.width = 5;
  img.height = 3;
  for (int i = 0; i < 15; ++i) img.values.push_back(std::uint16_t(i * 4369));  // up to 61166
  write_depth_png(dir / "d.png", img);
  const DepthImage16 back = read_depth_png(dir / "d.png");
  EXPECT_EQ(back.width, 5);
  EXPECT_EQ(back.height, 3);
  EXPECT_EQ(back.values, img.values);
  write_png(dir / "rgb.png", RgbImage(5, 3));
  expect_error<ParseError>([&] { read_depth_png(dir / "rgb.png"); },
                           {"rgb.png", "expected a 16-bit single-channel image, got 8-bit with 3"});
  test::write_text(dir / "junk.png", "not a png");
  expect_error<ParseError>([&] { read_depth_png(dir / "junk.png"); }, {"not a PNG file"});
  // The header is checked before OpenCV sees the data (fuzzing found its decoders allocating
  // what a 52-byte file claimed): a valid file whose IHDR claims 60000 x 60000 pixels, one cut
  // inside its header, one whose pixel data is damaged.
  const std::string png = read_file_bytes(dir / "d.png");
  std::string big = png;
  for (const int at : {16, 20}) big.replace(std::size_t(at), 4, std::string("\0\0\xEA\x60", 4));
  test::write_text(dir / "big.png", big);
  expect_error<ParseError>([&] { read_depth_png(dir / "big.png"); },
                           {"big.png", "60000 x 60000 pixels cannot come from a file of"});
  test::write_text(dir / "cut.png", png.substr(0, 20));
  expect_error<ParseError>([&] { read_depth_png(dir / "cut.png"); }, {"truncated PNG header"});
  std::string damaged = png;
  for (std::size_t i = 41; i < damaged.size() - 12; ++i) damaged[i] = char(0x5A);
  test::write_text(dir / "damaged.png", damaged);
  expect_error<ParseError>([&] { read_depth_png(dir / "damaged.png"); }, {"cannot decode"});
  // OpenCV throws its own exception for an empty buffer (a fuzzing finding).
  test::write_text(dir / "empty.png", "");
  expect_error<ParseError>([&] { read_depth_png(dir / "empty.png"); },
                           {"empty.png", "empty file, expected a 16-bit PNG"});
  expect_error<ParseError>([&] { read_depth_png(dir / "none.png"); }, {"none.png", "cannot open"});
  img.values.pop_back();
  expect_error<InvalidInput>([&] { write_depth_png(dir / "e.png", img); }, {"expected width"});
}

TEST(DepthFolder, WriteReadRoundTrip) {
  const std::vector<DepthFrame> frames = simulated_frames();
  ASSERT_EQ(frames.size(), 8u);  // 25 % of the 32 default poses
  for (double scale : {kTumDepthScale, 1000.0}) {
    test::TempDir dir;
    DepthFolderOptions o;
    o.depth_scale = scale;
    o.first_timestamp = 1305031102.175304;
    write_depth_folder(dir.path(), frames, o);
    EXPECT_TRUE(std::filesystem::exists(dir / "depth" / "1305031102.175304.png"));
    const auto back = read_depth_folder(dir.path(), small_K(), o);
    ASSERT_EQ(back.size(), frames.size());
    for (std::size_t i = 0; i < frames.size(); ++i) {
      EXPECT_FALSE(back[i].has_truth());
      EXPECT_EQ(back[i].width(), 64);
      EXPECT_LT(
          (back[i].camera.X_WC.matrix() - frames[i].camera.X_WC.matrix()).cwiseAbs().maxCoeff(),
          1e-6);
      ASSERT_EQ(back[i].depth.size(), frames[i].depth.size());
      for (std::size_t p = 0; p < frames[i].depth.size(); ++p) {
        const double expected = std::round(double(frames[i].depth[p]) * scale) / scale;
        EXPECT_NEAR(back[i].depth[p], expected, 1e-6);
        EXPECT_LE(std::abs(back[i].depth[p] - frames[i].depth[p]), 0.5 / scale + 1e-6);
      }
    }
  }
}

// A folder as the TUM benchmark ships it: ground truth at 100 Hz, depth at 30 Hz, clocks apart.
TEST(DepthFolder, ReadsTumFolderAssociatingNearestPose) {
  test::TempDir dir;
  std::filesystem::create_directories(dir / "depth");
  DepthImage16 img;
  img.width = 64;
  img.height = 48;
  img.values.assign(64 * 48, 5000);
  img.values[1] = 0;
  write_depth_png(dir / "depth" / "a.png", img);
  img.values.assign(64 * 48, 12345);
  write_depth_png(dir / "depth" / "b.png", img);
  test::write_text(dir / "depth.txt",
                   "# depth maps\n# file: 'rgbd_dataset_freiburg1_xyz.bag'\n# timestamp filename\n"
                   "1305031102.160407 depth/a.png\n1305031102.194330 depth/b.png\n");
  std::string gt = "# ground truth trajectory\n# timestamp tx ty tz qx qy qz qw\n";
  for (int k = 0; k < 10; ++k)
    gt += std::to_string(1305031102.1407 + 0.01 * k) + " " + std::to_string(k) + " 0 0 0 0 0 1\n";
  test::write_text(dir / "groundtruth.txt", gt);
  const auto frames = read_depth_folder(dir.path(), small_K());
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_FLOAT_EQ(frames[0].camera.X_WC.translation().x(), 2.f);  // .1607 nearest to .160407
  EXPECT_FLOAT_EQ(frames[1].camera.X_WC.translation().x(), 5.f);  // .1907 nearest to .194330
  EXPECT_FLOAT_EQ(frames[0].at(0, 0), 1.f);
  EXPECT_EQ(frames[0].at(0, 1), 0.f);
  EXPECT_FLOAT_EQ(frames[1].at(10, 10), 12345.f / 5000.f);
}

TEST(DepthFolder, BadInputNamesTheFile) {
  test::TempDir dir;
  const auto frames = simulated_frames();
  write_depth_folder(dir.path(), frames);
  const auto d = dir.path();
  // Intrinsics of another size.
  Intrinsics big = small_K();
  big.width = 640;
  expect_error<InvalidInput>([&] { read_depth_folder(d, big); },
                             {"0.000000.png", "image is 64x48, expected the intrinsics' 640x48"});
  // An image without a pose within 20 ms.
  { std::ofstream(d / "depth.txt", std::ios::app) << "5.0 depth/0.000000.png\n"; }
  expect_error<ParseError>([&] { read_depth_folder(d, small_K()); },
                           {"depth.txt line 11", "depth/0.000000.png: no pose",
                            "within 0.02 s of its timestamp 5.000000"});
  // A line that is not 'timestamp filename'.
  test::write_text(d / "depth.txt", "0 depth/0.000000.png\n0.1 two words\n");
  expect_error<ParseError>([&] { read_depth_folder(d, small_K()); },
                           {"depth.txt line 2: expected 'timestamp filename'"});
  test::write_text(d / "depth.txt", "x depth/0.000000.png\n");
  expect_error<ParseError>([&] { read_depth_folder(d, small_K()); },
                           {"depth.txt line 1", "timestamp 'x', expected a finite number"});
  // A missing image, an 8-bit image.
  test::write_text(d / "depth.txt", "0 depth/missing.png\n");
  expect_error<ParseError>([&] { read_depth_folder(d, small_K()); },
                           {"missing.png", "cannot open"});
  write_png(d / "depth" / "rgb.png", RgbImage(64, 48));
  test::write_text(d / "depth.txt", "0 depth/rgb.png\n");
  expect_error<ParseError>([&] { read_depth_folder(d, small_K()); },
                           {"rgb.png", "16-bit single-channel"});
  // A bad pose line; missing files.
  test::write_text(d / "groundtruth.txt", "0 0 0 0 0 0 0 1\n0.1 0 0 0 0 0 0\n");
  expect_error<ParseError>([&] { read_depth_folder(d, small_K()); },
                           {"groundtruth.txt line 2", "7 fields"});
  std::filesystem::remove(d / "groundtruth.txt");
  expect_error<ParseError>([&] { read_depth_folder(d, small_K()); },
                           {"groundtruth.txt", "cannot open"});
  std::filesystem::remove(d / "depth.txt");
  expect_error<ParseError>([&] { read_depth_folder(d, small_K()); }, {"depth.txt", "cannot open"});
  DepthFolderOptions o;
  o.depth_scale = 0;
  expect_error<InvalidInput>([&] { read_depth_folder(d, small_K(), o); }, {"depth_scale"});
}

TEST(DepthFolder, WriterRefusesDepthThatDoesNotFit) {
  test::TempDir dir;
  auto frames = simulated_frames();
  frames[2].depth[70] = 14.0f;  // > 65535 / 5000 = 13.107 m
  expect_error<InvalidInput>([&] { write_depth_folder(dir / "a", frames); },
                             {"frame 2: pixel 70 (row 1, col 6)", "expected 0 (none)"});
  frames[2].depth[70] = -0.5f;
  expect_error<InvalidInput>([&] { write_depth_folder(dir / "a", frames); }, {"frame 2: pixel 70"});
  frames[2].depth[70] = std::nanf("");
  expect_error<InvalidInput>([&] { write_depth_folder(dir / "a", frames); }, {"frame 2: pixel 70"});
  EXPECT_FALSE(std::filesystem::exists(dir / "a"));  // nothing written
  frames[2].depth[70] = 1.f;
  frames[3].depth.pop_back();
  expect_error<InvalidInput>([&] { write_depth_folder(dir / "a", frames); },
                             {"frame 3: depth has"});
  frames[3].depth.push_back(0.f);
  DepthFolderOptions o;
  o.frame_period = 0;
  expect_error<InvalidInput>([&] { write_depth_folder(dir / "a", frames, o); }, {"frame_period"});
  // At 1000 per metre, 14 m fits (14000 <= 65535).
  frames[2].depth[70] = 14.0f;
  o = {};
  o.depth_scale = 1000;
  EXPECT_NO_THROW(write_depth_folder(dir / "b", frames, o));
}

}  // namespace
}  // namespace partgrasp
