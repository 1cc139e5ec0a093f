// Convex pieces for physics: a labelled mesh as a set of boxes, each inside one part.
//
// MuJoCo collides convex shapes only, so a mug (hollow, with a handle loop) must become convex
// pieces. Debian 12 packages no convex-decomposition library (no V-HACD, no CoACD), and a
// convex hull per part would fill the mug and close the handle's loop. So partgrasp voxelises:
//
//  1. surface: every face is sampled at half the voxel size; a cell holding a sample is shell,
//     labelled with the face label most of its samples carry (ties: the smaller label);
//  2. solid: the cells the outside cannot reach (a 6-connected flood fill from the grid's
//     padded border through non-shell cells) are interior, labelled as their nearest shell
//     cell (a breadth-first fill from the shell, in cell order);
//  3. boxes: solid cells of one label are merged greedily into axis-aligned boxes (runs along
//     x, then rows along y, then slabs along z).
//
// Why boxes: MuJoCo's box-box collision gives several contact points per pair (a finger pad on
// a wall is a stable patch, not one point), the method never fails on thin, open or
// self-intersecting meshes (a hull of nearly coplanar points does), and every box carries one
// part label, so a contact says which part a finger touches. The cost: the solid grows by up to
// one voxel outward (the shell cells hold the surface), so walls come out up to two voxels
// thicker; 2.5 mm voxels keep a 3 cm handle loop open.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "partgrasp/engine/tri_mesh.hpp"

namespace partgrasp {

struct PartBox {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();     // the mesh's frame, m
  Eigen::Vector3d half_size = Eigen::Vector3d::Zero();  // > 0 on every axis
  std::int32_t label = -1;                              // the mesh's face label, -1 none
};

struct BoxDecompositionOptions {
  double voxel = 0.0025;              // cell edge, m, > 0
  std::int64_t max_cells = 20000000;  // refuse grids larger than this (a too small voxel)
};

// The boxes of `mesh` (see the file comment), in a deterministic order. Throws InvalidInput for a
// mesh without faces, a non-positive voxel, or a grid of more than max_cells (naming its size).
std::vector<PartBox> decompose_into_boxes(const TriMesh& mesh,
                                          const BoxDecompositionOptions& options = {});

}  // namespace partgrasp
