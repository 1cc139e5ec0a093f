// Conversions between SurfelCloud and PCL point clouds (architecture.md §3). The only public
// header that exposes PCL types: include it from .cpp files only, where PCL is wanted anyway.
//
// Field mapping of pcl::PointSurfel:
//   x y z                    <-> positions
//   normal_x normal_y normal_z <-> normals
//   radius                   <-> radii
//   r g b a (rgba)           <-> colors: a = 255 marks a coloured point; a cloud without
//                                colours is written with rgba = 0 (PCL's default-constructed
//                                value), and read back without colours.
//   confidence, curvature    written as 0, ignored when read.
// PointSurfel has no label field, so labels travel beside the PCL cloud as a vector with one
// entry per point (the cloud's `labels` on the way out, an argument on the way in).
#pragma once

#include <cstdint>
#include <span>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "partgrasp/engine/surfel_cloud.hpp"

namespace partgrasp {

// The surfels as PCL points, in the same order; width = size, height = 1, is_dense = true.
// Labels and the label set are not carried (read them from `cloud.labels`). The values are
// copied as they are, without validation; throws InvalidInput only when the positions or
// normals plane does not hold 3 values per surfel (the same for the helpers below).
pcl::PointCloud<pcl::PointSurfel> to_pcl_surfels(const SurfelCloud& cloud);

// The PCL points as surfels, in the same order. `labels` is empty (no labels) or holds one label
// per point; `label_set` names them. Colours are read when any point has a non-zero alpha.
// The result is not validated (PCL clouds often carry zero radii or NaN normals): call
// validate() or estimate_normals()/reference_radii() as the source requires. Throws
// InvalidInput when `labels` is neither empty nor one per point.
SurfelCloud from_pcl_surfels(const pcl::PointCloud<pcl::PointSurfel>& points,
                             std::span<const std::int32_t> labels = {}, LabelSet label_set = {});

// Positions only, in surfel order (for kd-trees and PCL algorithms that need xyz).
pcl::PointCloud<pcl::PointXYZ> to_pcl_xyz(const SurfelCloud& cloud);
// Positions and normals, in surfel order (curvature 0).
pcl::PointCloud<pcl::PointNormal> to_pcl_point_normals(const SurfelCloud& cloud);

}  // namespace partgrasp
