// Every input the fuzzers found (tests/data/fuzz-regressions/<target>/, docs/fuzzing.md) read
// again by the reader its target fuzzes: each must give a result or one of partgrasp's typed
// errors, never another exception or a crash. The targets and their readers are those of
// tests/fuzz/*_fuzz.cpp.
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "partgrasp/engine/cloud_io.hpp"
#include "partgrasp/engine/depth_png.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"
#include "partgrasp/engine/mesh_io.hpp"
#include "partgrasp/pipeline/motion/trajectory.hpp"
#include "partgrasp/pipeline/motion/urdf_robot.hpp"
#include "partgrasp/pipeline/recognition/part_dataset.hpp"
#include "partgrasp/pipeline/scan/scan_path.hpp"
#include "partgrasp/pipeline/synth/scene.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

namespace fs = std::filesystem;

// The reader of each fuzz target, on a file holding the input (named as the reader expects).
using Reader = std::function<void(const fs::path& input, const test::TempDir& scratch)>;

fs::path copy_as(const fs::path& input, const test::TempDir& scratch, const std::string& name) {
  fs::copy_file(input, scratch / name, fs::copy_options::overwrite_existing);
  return scratch / name;
}

const std::map<std::string, Reader>& readers() {
  static const std::map<std::string, Reader> r = {
      {"mesh_off", [](auto& in, auto& s) { read_mesh(copy_as(in, s, "x.off")); }},
      {"mesh_obj", [](auto& in, auto& s) { read_mesh(copy_as(in, s, "x.obj")); }},
      {"mesh_ply", [](auto& in, auto& s) { read_mesh(copy_as(in, s, "x.ply")); }},
      {"cloud_pcd", [](auto& in, auto& s) { read_cloud_file(copy_as(in, s, "x.pcd")); }},
      {"cloud_ply", [](auto& in, auto& s) { read_cloud_file(copy_as(in, s, "x.ply")); }},
      {"gzip", [](auto& in, auto& s) { read_mesh(copy_as(in, s, "x.off.gz")); }},
      {"lzf",
       [](auto& in, auto&) {
         const std::string bytes = read_file_bytes(in);
         if (bytes.size() < 4) return;
         std::uint32_t expected = 0;
         std::memcpy(&expected, bytes.data(), 4);
         lzf_decompress(std::string_view(bytes).substr(4), expected & ((1u << 20) - 1), "x.pcd");
       }},
      {"depth_png", [](auto& in, auto& s) { read_depth_png(copy_as(in, s, "x.png")); }},
      {"trajectory_json",
       [](auto& in, auto& s) { read_trajectory_json(copy_as(in, s, "x.json")); }},
      {"trajectory_csv", [](auto& in, auto& s) { read_trajectory_csv(copy_as(in, s, "x.csv")); }},
      {"scene_json", [](auto& in, auto&) { parse_scene_json(read_file_bytes(in), "x.json"); }},
      {"pose_text", [](auto& in, auto&) { parse_pose_text(read_file_bytes(in), "x.txt"); }},
      {"part_dataset", [](auto& in, auto&) { parse_part_dataset(read_file_bytes(in), "x.pgds"); }},
      {"urdf", [](auto& in, auto&) { parse_robot_urdf(read_file_bytes(in), "x.urdf"); }},
  };
  return r;
}

TEST(FuzzRegressions, EveryFindingGivesAResultOrATypedError) {
  const fs::path root = test::test_data_dir() / "fuzz-regressions";
  ASSERT_TRUE(fs::is_directory(root)) << root;
  int replayed = 0;
  for (const fs::directory_entry& target : fs::directory_iterator(root)) {
    const std::string name = target.path().filename().string();
    const auto reader = readers().find(name);
    ASSERT_NE(reader, readers().end()) << "no reader for fuzz target folder " << name;
    for (const fs::directory_entry& input : fs::directory_iterator(target.path())) {
      SCOPED_TRACE(input.path().string());
      const test::TempDir scratch("partgrasp-fuzz-regression");
      try {
        reader->second(input.path(), scratch);
      } catch (const Error&) {
        // a typed error: what a bad file must give
      } catch (const std::exception& e) {
        ADD_FAILURE() << "untyped exception: " << e.what();
      }
      ++replayed;
    }
  }
  EXPECT_GE(replayed, 1);
}

}  // namespace
}  // namespace partgrasp
