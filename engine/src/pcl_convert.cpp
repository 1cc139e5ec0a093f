#include "partgrasp/engine/pcl_convert.hpp"

#include <string>

#include "partgrasp/engine/error.hpp"

namespace partgrasp {
namespace {

template <typename PointT>
void set_organisation(pcl::PointCloud<PointT>& out) {
  out.width = static_cast<std::uint32_t>(out.size());
  out.height = 1;
  out.is_dense = true;
}

// The planes the conversions read must be complete; the rest of the invariants are the
// caller's (validate()).
void check_planes(const SurfelCloud& cloud, bool with_normals, const char* fn) {
  const std::size_t n = cloud.size();
  auto bad = [&](const char* plane, std::size_t got) {
    throw InvalidInput(std::string(fn) + ": " + plane + " has " + std::to_string(got) +
                       " values, expected " + std::to_string(3 * n) + " (" + std::to_string(n) +
                       " surfels)");
  };
  if (cloud.positions.size() != 3 * n) bad("positions", cloud.positions.size());
  if (with_normals && cloud.normals.size() != 3 * n) bad("normals", cloud.normals.size());
}

// Surfel i's position and normal into a PCL point with x y z and normal_x normal_y normal_z.
template <class Point>
void copy_position_and_normal(const SurfelCloud& cloud, std::size_t i, Point& p) {
  p.x = cloud.positions[3 * i];
  p.y = cloud.positions[3 * i + 1];
  p.z = cloud.positions[3 * i + 2];
  p.normal_x = cloud.normals[3 * i];
  p.normal_y = cloud.normals[3 * i + 1];
  p.normal_z = cloud.normals[3 * i + 2];
}

}  // namespace

pcl::PointCloud<pcl::PointSurfel> to_pcl_surfels(const SurfelCloud& cloud) {
  check_planes(cloud, true, "to_pcl_surfels");
  const std::size_t n = cloud.size();
  pcl::PointCloud<pcl::PointSurfel> out;
  out.resize(n);
  const bool coloured = cloud.colors.size() == 3 * n && n > 0;
  for (std::size_t i = 0; i < n; ++i) {
    pcl::PointSurfel& p = out[i];
    copy_position_and_normal(cloud, i, p);
    p.radius = cloud.radii[i];
    p.confidence = 0.f;
    p.curvature = 0.f;
    if (coloured) {
      p.r = cloud.colors[3 * i];
      p.g = cloud.colors[3 * i + 1];
      p.b = cloud.colors[3 * i + 2];
      p.a = 255;
    } else {
      p.rgba = 0;
    }
  }
  set_organisation(out);
  return out;
}

SurfelCloud from_pcl_surfels(const pcl::PointCloud<pcl::PointSurfel>& points,
                             std::span<const std::int32_t> labels, LabelSet label_set) {
  const std::size_t n = points.size();
  if (!labels.empty() && labels.size() != n)
    throw InvalidInput("from_pcl_surfels: " + std::to_string(labels.size()) +
                       " labels for a cloud of " + std::to_string(n) +
                       " points, expected none or one per point");
  bool coloured = false;
  for (const auto& p : points) coloured = coloured || p.a != 0;

  SurfelCloud out;
  out.resize(n);
  if (!labels.empty()) out.labels.assign(labels.begin(), labels.end());
  if (coloured) out.colors.resize(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const pcl::PointSurfel& p = points[i];
    out.positions[3 * i] = p.x;
    out.positions[3 * i + 1] = p.y;
    out.positions[3 * i + 2] = p.z;
    out.normals[3 * i] = p.normal_x;
    out.normals[3 * i + 1] = p.normal_y;
    out.normals[3 * i + 2] = p.normal_z;
    out.radii[i] = p.radius;
    if (coloured) {
      out.colors[3 * i] = p.r;
      out.colors[3 * i + 1] = p.g;
      out.colors[3 * i + 2] = p.b;
    }
  }
  out.label_set = std::move(label_set);
  return out;
}

pcl::PointCloud<pcl::PointXYZ> to_pcl_xyz(const SurfelCloud& cloud) {
  check_planes(cloud, false, "to_pcl_xyz");
  pcl::PointCloud<pcl::PointXYZ> out;
  out.resize(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i)
    out[i] = pcl::PointXYZ(cloud.positions[3 * i], cloud.positions[3 * i + 1],
                           cloud.positions[3 * i + 2]);
  set_organisation(out);
  return out;
}

pcl::PointCloud<pcl::PointNormal> to_pcl_point_normals(const SurfelCloud& cloud) {
  check_planes(cloud, true, "to_pcl_point_normals");
  pcl::PointCloud<pcl::PointNormal> out;
  out.resize(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    pcl::PointNormal& p = out[i];
    copy_position_and_normal(cloud, i, p);
    p.curvature = 0.f;
  }
  set_organisation(out);
  return out;
}

}  // namespace partgrasp
