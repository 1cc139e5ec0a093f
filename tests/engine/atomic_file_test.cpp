// Writers never leave a partial file: the process is killed half-way through writing (the
// PARTGRASP_TEST_ABORT_AFTER_BYTES hook of atomic_file.cpp aborts it, as a kill would), and the
// target is then exactly the old file, or absent when there was none. The partial data is in
// the temporary beside it, which shows that the abort did come mid-write.
#include "partgrasp/engine/atomic_file.hpp"

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "partgrasp/engine/cloud_io.hpp"
#include "partgrasp/engine/file_bytes.hpp"
#include "partgrasp/engine/image_io.hpp"
#include "partgrasp/engine/mesh_io.hpp"
#include "test_support.hpp"

namespace partgrasp {
namespace {

namespace fs = std::filesystem;

SurfelCloud line_cloud(int n) {
  SurfelCloud c;
  for (int i = 0; i < n; ++i) c.push_back({0.001f * i, 0.f, 1.f}, {0, 0, 1}, 0.004f);
  return c;
}

// The temporaries a killed writer left beside `path`, and their sizes.
std::vector<std::uintmax_t> leftover_sizes(const fs::path& path) {
  std::vector<std::uintmax_t> sizes;
  const std::string prefix = path.filename().string() + ".tmp-";
  for (const fs::directory_entry& e : fs::directory_iterator(path.parent_path()))
    if (e.path().filename().string().rfind(prefix, 0) == 0) sizes.push_back(e.file_size());
  return sizes;
}

// Runs `write` in a child process that aborts after `bytes` bytes. The "fast" death test style
// forks at this point, so the child writes into the parent's folder (the "threadsafe" style
// would run the test again from its start, in a folder of its own).
template <class Write>
void die_writing(std::uint64_t bytes, Write&& write) {
  GTEST_FLAG_SET(death_test_style, "fast");
  EXPECT_DEATH(
      {
        setenv("PARTGRASP_TEST_ABORT_AFTER_BYTES", std::to_string(bytes).c_str(), 1);
        write();
      },
      "");
}

TEST(AtomicWrite, KilledMidWriteLeavesTheOldFileOrNone) {
  const test::TempDir dir("partgrasp-atomic");
  const SurfelCloud big = line_cloud(20000);

  // A cloud over an old one (ASCII PCD, hundreds of kB).
  const fs::path cloud = dir / "cloud.pcd";
  write_cloud(line_cloud(10), cloud, {.encoding = CloudEncoding::ascii});
  const std::string old_cloud = read_file_bytes(cloud);
  die_writing(4096, [&] { write_cloud(big, cloud, {.encoding = CloudEncoding::ascii}); });
  EXPECT_EQ(read_file_bytes(cloud), old_cloud);
  EXPECT_EQ(leftover_sizes(cloud), std::vector<std::uintmax_t>{4096});

  // A mesh where there was none.
  const fs::path mesh = dir / "mesh.ply";
  TriMesh m;
  for (int i = 0; i < 3000; ++i) m.vertices.push_back({float(i), 0.f, 0.f});
  for (int i = 0; i + 2 < 3000; ++i) m.faces.push_back({i, i + 1, i + 2});
  die_writing(1000, [&] { write_mesh(m, mesh); });
  EXPECT_FALSE(fs::exists(mesh));
  EXPECT_EQ(leftover_sizes(mesh), std::vector<std::uintmax_t>{1000});

  // A PNG over an old one.
  const fs::path png = dir / "image.png";
  write_png(png, RgbImage(4, 4));
  const std::string old_png = read_file_bytes(png);
  RgbImage noise(256, 256);
  for (std::size_t i = 0; i < noise.rgb.size(); ++i) noise.rgb[i] = std::uint8_t(i * 7919 % 251);
  die_writing(100, [&] { write_png(png, noise); });
  EXPECT_EQ(read_file_bytes(png), old_png);

  // Without the hook the same writes complete.
  write_cloud(big, cloud, {.encoding = CloudEncoding::ascii});
  EXPECT_EQ(read_cloud(cloud).size(), big.size());
  write_mesh(m, mesh);
  EXPECT_EQ(read_mesh(mesh).num_faces(), m.num_faces());
}

}  // namespace
}  // namespace partgrasp
