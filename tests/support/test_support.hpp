// Helpers shared by the test programs: where optional data lives, temporary folders.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include <gtest/gtest.h>

namespace partgrasp::test {

// ../shared/data/psb when it is present (or $PARTGRASP_SHARED_DIR/data/psb), else nullopt.
std::optional<std::filesystem::path> psb_dir();
// ../shared/data/bish-vectors when present.
std::optional<std::filesystem::path> bish_vectors_dir();
// tests/data in the source tree.
std::filesystem::path test_data_dir();

// A fresh empty folder under the system temp dir, removed when the object dies.
class TempDir {
 public:
  explicit TempDir(const std::string& tag = "partgrasp-test");
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// Sets an environment variable for the scope's life and restores the old value.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value);
  ~ScopedEnv();
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* name_;
  std::optional<std::string> old_;
};

// Writes `text` to `path` as is (bytes).
void write_text(const std::filesystem::path& path, const std::string& text);

// Runs `f`, expects an exception of type E and returns its what() ("" after a failure: another
// exception type, or none).
template <class E, class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw the wrong exception type: " << e.what();
    return "";
  }
  ADD_FAILURE() << "did not throw";
  return "";
}

}  // namespace partgrasp::test

// Skips the current test, saying why, when the PSB copy is absent.
#define PARTGRASP_REQUIRE_PSB(var)                                                    \
  const auto var##_opt = ::partgrasp::test::psb_dir();                                \
  if (!var##_opt) GTEST_SKIP() << "../shared/data/psb not present: PSB test skipped"; \
  const std::filesystem::path var = *var##_opt

#include "partgrasp/engine/camera.hpp"
#include "partgrasp/engine/surfel_cloud.hpp"

namespace partgrasp::test {

// Spec §1.5 steps 2-3 written plainly, the reference the projector tests check backends
// against: for a surfel (centre p_C, normal n_C, radius r, camera frame, not culled) the depth
// t of its hit on the ray through the centre of pixel (row, col), or nullopt where the pixel
// centre lies outside the square of side 2 r f / z, the ray grazes the disc (|cos| < 0.05), or
// misses it.
std::optional<float> disc_hit_depth(const Camera& cam, const Eigen::Vector3f& p_C,
                                    const Eigen::Vector3f& n_C, float r, int row, int col);

// n surfels on a sphere (Fibonacci points), outward normals, radius `surfel_radius`.
SurfelCloud sphere_cloud(int n, float sphere_radius, float surfel_radius,
                         const Eigen::Vector3f& centre = Eigen::Vector3f::Zero());
// n surfels uniform in [-1, 1]^3 with random unit normals and radii in [r_min, r_max];
// labels 0..labels-1 (none if labels == 0). Fixed PRNG: identical on every platform.
SurfelCloud random_cloud(int n, std::uint64_t seed, float r_min, float r_max, int labels = 0);

}  // namespace partgrasp::test
