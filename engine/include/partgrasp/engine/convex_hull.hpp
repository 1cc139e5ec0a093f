// The convex hull of points in a plane: scene composition keeps objects' footprints apart with
// it, perception measures the table top with it.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace partgrasp {

// Counter-clockwise, without collinear points (Andrew's monotone chain). Fewer than 3 distinct
// points give those points.
std::vector<Eigen::Vector2d> convex_hull_2d(std::vector<Eigen::Vector2d> points);

}  // namespace partgrasp
