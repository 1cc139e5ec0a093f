#include "partgrasp/engine/surfel_cloud.hpp"

#include <cmath>
#include <sstream>

#include "partgrasp/engine/error.hpp"

namespace partgrasp {

int LabelSet::find(std::string_view name) const {
  for (int i = 0; i < size(); ++i)
    if (entries[i].name == name) return i;
  return -1;
}

int LabelSet::find_color(std::uint8_t r, std::uint8_t g, std::uint8_t b) const {
  for (int i = 0; i < size(); ++i) {
    const auto& c = entries[i].rgb;
    if (c[0] == r && c[1] == g && c[2] == b) return i;
  }
  return -1;
}

int LabelSet::add(std::string name) {
  std::uint8_t rgb[3];
  default_label_color(size(), rgb);
  return add(std::move(name), rgb[0], rgb[1], rgb[2]);
}

int LabelSet::add(std::string name, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  entries.push_back({std::move(name), {r, g, b}});
  return size() - 1;
}

void default_label_color(int index, std::uint8_t rgb[3]) {
  // A fixed palette of well-separated colours, then golden-ratio hues for the rest.
  static constexpr std::uint8_t kPalette[][3] = {
      {228, 26, 28},   {55, 126, 184}, {77, 175, 74}, {152, 78, 163}, {255, 127, 0}, {166, 86, 40},
      {247, 129, 191}, {0, 139, 139},  {153, 153, 0}, {0, 0, 128},    {128, 0, 0},   {0, 100, 0}};
  constexpr int kCount = sizeof(kPalette) / sizeof(kPalette[0]);
  if (index >= 0 && index < kCount) {
    for (int k = 0; k < 3; ++k) rgb[k] = kPalette[index][k];
    return;
  }
  const double h = std::fmod(0.618033988749895 * index, 1.0) * 6.0;
  const double x = 1.0 - std::fabs(std::fmod(h, 2.0) - 1.0);
  double rgbf[3] = {0, 0, 0};
  const int sector = static_cast<int>(h) % 6;
  const int order[6][3] = {{0, 1, 2}, {1, 0, 2}, {2, 0, 1}, {2, 1, 0}, {1, 2, 0}, {0, 2, 1}};
  rgbf[order[sector][0]] = 1.0;
  rgbf[order[sector][1]] = x;
  for (int k = 0; k < 3; ++k) rgb[k] = static_cast<std::uint8_t>(40 + 170 * rgbf[k]);  // <= 210
}

void SurfelCloud::reserve(std::size_t n) {
  positions.reserve(3 * n);
  normals.reserve(3 * n);
  radii.reserve(n);
}

void SurfelCloud::resize(std::size_t n) {
  positions.resize(3 * n);
  normals.resize(3 * n);
  radii.resize(n);
  if (has_labels()) labels.resize(n, -1);
  if (has_colors()) colors.resize(3 * n);
}

void SurfelCloud::push_back(const Eigen::Vector3f& p, const Eigen::Vector3f& n, float r) {
  const bool labelled = has_labels(), coloured = has_colors();
  positions.insert(positions.end(), {p.x(), p.y(), p.z()});
  normals.insert(normals.end(), {n.x(), n.y(), n.z()});
  radii.push_back(r);
  if (labelled) labels.push_back(-1);
  if (coloured) colors.insert(colors.end(), {0, 0, 0});
}

using Map3 = Eigen::Map<Eigen::Matrix<float, 3, Eigen::Dynamic>>;
using ConstMap3 = Eigen::Map<const Eigen::Matrix<float, 3, Eigen::Dynamic>>;

ConstMap3 SurfelCloud::position_matrix() const {
  return ConstMap3(positions.data(), 3, Eigen::Index(size()));
}
ConstMap3 SurfelCloud::normal_matrix() const {
  return ConstMap3(normals.data(), 3, Eigen::Index(size()));
}
Map3 SurfelCloud::position_matrix() {
  return Map3(positions.data(), 3, Eigen::Index(size()));
}
Map3 SurfelCloud::normal_matrix() {
  return Map3(normals.data(), 3, Eigen::Index(size()));
}

namespace {

[[noreturn]] void fail(std::string_view what, std::size_t i, const std::string& msg) {
  std::ostringstream s;
  s << what << ": surfel " << i << ": " << msg;
  throw InvalidInput(s.str());
}

std::string fmt3(const float* v) {
  std::ostringstream s;
  s << "(" << v[0] << ", " << v[1] << ", " << v[2] << ")";
  return s.str();
}

}  // namespace

void validate(const SurfelCloud& c, std::string_view what) {
  const std::size_t n = c.radii.size();
  auto size_error = [&](const char* plane, std::size_t got, std::size_t want) {
    std::ostringstream s;
    s << what << ": " << plane << " has " << got << " values, expected " << want << " (" << n
      << " surfels)";
    throw InvalidInput(s.str());
  };
  if (c.positions.size() != 3 * n) size_error("positions", c.positions.size(), 3 * n);
  if (c.normals.size() != 3 * n) size_error("normals", c.normals.size(), 3 * n);
  if (!c.labels.empty() && c.labels.size() != n) size_error("labels", c.labels.size(), n);
  if (!c.colors.empty() && c.colors.size() != 3 * n) size_error("colors", c.colors.size(), 3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const float* p = &c.positions[3 * i];
    const float* nn = &c.normals[3 * i];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
      fail(what, i, "position " + fmt3(p) + ", expected finite coordinates");
    if (!std::isfinite(nn[0]) || !std::isfinite(nn[1]) || !std::isfinite(nn[2]))
      fail(what, i, "normal " + fmt3(nn) + ", expected finite components");
    const float len = std::sqrt(nn[0] * nn[0] + nn[1] * nn[1] + nn[2] * nn[2]);
    if (std::fabs(len - 1.f) > 1e-3f)
      fail(what, i,
           "normal " + fmt3(nn) + " has length " + std::to_string(len) + ", expected unit length");
    if (!std::isfinite(c.radii[i]) || !(c.radii[i] > 0.f))
      fail(what, i, "radius " + std::to_string(c.radii[i]) + " m, expected > 0");
    if (!c.labels.empty()) {
      const int l = c.labels[i];
      if (l < -1 || (!c.label_set.empty() && l >= c.label_set.size()))
        fail(what, i,
             "label " + std::to_string(l) + ", expected -1 or an index below " +
                 std::to_string(c.label_set.size()));
    }
  }
}

Aabb bounds(const SurfelCloud& cloud) {
  if (cloud.empty()) throw InvalidInput("bounds: the cloud is empty");
  const auto P = cloud.position_matrix();
  return {P.rowwise().minCoeff(), P.rowwise().maxCoeff()};
}

Eigen::Vector3f centroid(const SurfelCloud& cloud) {
  if (cloud.empty()) throw InvalidInput("centroid: the cloud is empty");
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < cloud.size(); ++i) sum += cloud.position(i).cast<double>();
  return (sum / double(cloud.size())).cast<float>();
}

SurfelCloud select_surfels(const SurfelCloud& cloud, std::span<const std::uint8_t> keep) {
  if (keep.size() != cloud.size())
    throw InvalidInput("select_surfels: " + std::to_string(keep.size()) + " flags for " +
                       std::to_string(cloud.size()) + " surfels");
  SurfelCloud out;
  out.label_set = cloud.label_set;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!keep[i]) continue;
    for (int k = 0; k < 3; ++k) {
      out.positions.push_back(cloud.positions[3 * i + k]);
      out.normals.push_back(cloud.normals[3 * i + k]);
      if (cloud.has_colors()) out.colors.push_back(cloud.colors[3 * i + k]);
    }
    out.radii.push_back(cloud.radii[i]);
    if (cloud.has_labels()) out.labels.push_back(cloud.labels[i]);
  }
  return out;
}

}  // namespace partgrasp
