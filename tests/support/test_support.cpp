#include "test_support.hpp"

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <random>

#include <unistd.h>

namespace partgrasp::test {
namespace fs = std::filesystem;

static fs::path shared_dir() {
  if (const char* env = std::getenv("PARTGRASP_SHARED_DIR"); env && *env) return env;
  return PARTGRASP_SHARED_DIR;
}

std::optional<fs::path> psb_dir() {
  const fs::path p = shared_dir() / "data" / "psb";
  if (fs::exists(p / "categories.tsv")) return p;
  return std::nullopt;
}

std::optional<fs::path> bish_vectors_dir() {
  const fs::path p = shared_dir() / "data" / "bish-vectors";
  if (fs::exists(p / "rows.tsv")) return p;
  return std::nullopt;
}

fs::path test_data_dir() {
  return PARTGRASP_TEST_DATA_DIR;
}

TempDir::TempDir(const std::string& tag) {
  static std::atomic<int> counter{0};
  path_ = fs::temp_directory_path() /
          (tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  fs::remove_all(path_);
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

ScopedEnv::ScopedEnv(const char* name, const char* value) : name_(name) {
  if (const char* old = std::getenv(name)) old_ = old;
  setenv(name, value, 1);
}

ScopedEnv::~ScopedEnv() {
  if (old_)
    setenv(name_, old_->c_str(), 1);
  else
    unsetenv(name_);
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

}  // namespace partgrasp::test

namespace partgrasp::test {

SurfelCloud sphere_cloud(int n, float sphere_radius, float surfel_radius,
                         const Eigen::Vector3f& centre) {
  SurfelCloud c;
  c.reserve(n);
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int k = 0; k < n; ++k) {
    const double z = 1.0 - (2.0 * k + 1.0) / n, s = std::sqrt(1.0 - z * z), phi = k * golden;
    const Eigen::Vector3f d(float(s * std::cos(phi)), float(s * std::sin(phi)), float(z));
    c.push_back(centre + sphere_radius * d, d.normalized(), surfel_radius);
  }
  return c;
}

namespace {
// splitmix64: a fixed generator whose output is the same everywhere.
struct SplitMix {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  float uniform() { return float(next() >> 40) / float(1u << 24); }  // [0, 1)
};
}  // namespace

SurfelCloud random_cloud(int n, std::uint64_t seed, float r_min, float r_max, int labels) {
  SplitMix rng{seed};
  SurfelCloud c;
  c.reserve(n);
  for (int i = 0; i < labels; ++i) c.label_set.add("part" + std::to_string(i));
  std::vector<std::int32_t> label_values;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3f p(2 * rng.uniform() - 1, 2 * rng.uniform() - 1, 2 * rng.uniform() - 1);
    Eigen::Vector3f nrm;
    do {
      nrm = {2 * rng.uniform() - 1, 2 * rng.uniform() - 1, 2 * rng.uniform() - 1};
    } while (nrm.norm() < 0.1f || nrm.norm() > 1.f);
    c.push_back(p, nrm.normalized(), r_min + (r_max - r_min) * rng.uniform());
    if (labels > 0) label_values.push_back(int(rng.next() % labels));
  }
  c.labels = std::move(label_values);
  return c;
}

}  // namespace partgrasp::test

namespace partgrasp::test {

std::optional<float> disc_hit_depth(const Camera& cam, const Eigen::Vector3f& p,
                                    const Eigen::Vector3f& n, float r, int row, int col) {
  // Step 2: the pixel centre lies in the square of side 2 r f / z.
  const float u0 = cam.K.fx * p.x() / p.z() + cam.K.cx;
  const float v0 = cam.K.fy * p.y() / p.z() + cam.K.cy;
  const float hx = r * cam.K.fx / p.z(), hy = r * cam.K.fy / p.z();
  if (std::fabs(col + 0.5f - u0) > hx || std::fabs(row + 0.5f - v0) > hy) return std::nullopt;
  // Step 3: the pixel ray meets the disc, not at a grazing angle.
  const Eigen::Vector3f l = cam.pixel_ray_C(row, col);
  if (std::fabs(l.normalized().dot(n.normalized())) < 0.05f) return std::nullopt;
  const float t = p.dot(n) / l.dot(n);
  if (t <= 0 || (t * l - p).squaredNorm() > r * r) return std::nullopt;
  return t;
}

}  // namespace partgrasp::test
