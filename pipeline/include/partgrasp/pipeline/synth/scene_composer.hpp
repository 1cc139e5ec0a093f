// Random tabletop scenes of procedural objects (pipeline/synth/object_families.hpp), placed
// upright on the table without touching each other.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "partgrasp/pipeline/synth/scene.hpp"

namespace partgrasp {

struct ComposeOptions {
  std::uint64_t seed = 0;
  int object_count = 3;  // K >= 0
  // The categories to draw from (families of synth_categories()); empty = all of them. Each
  // may appear once; the scene takes them round-robin from a seeded shuffle of this list, so a
  // scene with K <= list size has K different categories.
  std::vector<std::string> categories;
  Table table;
  double clearance = 0.02;            // smallest gap between the xy footprints of two objects, m
  double edge_margin = 0.02;          // smallest gap between a footprint and the table's edge, m
  int max_tries = 500;                // placement attempts per object before giving up
  std::optional<ScanPath> scan_path;  // copied into the scene as is
};

// A scene of options.object_count family objects standing on options.table.
//
// Object i is family c_i = shuffled_categories[i mod n], seed = SplitMix64(seed, i + 1).next(),
// named "<category>_<k>" (k counts the objects of that category so far). It is placed upright
// (its family pose rotated about z by a yaw uniform in [0, 360°)), its lowest vertex on the
// table top (z = table.height), its xy footprint (the exact convex hull of its vertices' xy
// projection) inside the table shrunk by edge_margin, and separated from every footprint placed
// before it by at least `clearance` along some edge normal of the two hulls (a separating axis;
// this guarantees a Euclidean gap >= clearance, and may refuse a few placements whose true gap
// is just above it). Positions are drawn by rejection sampling, at most max_tries per object.
// Object i's placement draws come from its own stream SplitMix64(seed, 2^32 + i), so the
// first K objects of a scene with K + 1 are those of the scene with K.
//
// Deterministic: the same options give the same scene on every platform. Scene::seed = seed.
// Throws InvalidInput for bad options (negative count, unknown or repeated category, a
// non-finite or negative clearance or margin, a bad table, max_tries < 1) and NoSolution when
// object i cannot be placed after max_tries attempts, saying how many objects were placed.
Scene compose_scene(const ComposeOptions& options);

}  // namespace partgrasp
