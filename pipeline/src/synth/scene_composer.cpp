#include "partgrasp/pipeline/synth/scene_composer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>

#include <Eigen/Geometry>

#include "partgrasp/engine/convex_hull.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"
#include "partgrasp/engine/random.hpp"
#include "partgrasp/pipeline/synth/object_families.hpp"

namespace partgrasp {

namespace {

// A length for a message: 6 significant digits, no trailing zeros ("0.8", not "0.800000").
std::string metres(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// The largest gap between the projections of `a` and `b` on the outward edge normals of `a`
// (both counter-clockwise hulls). A positive value is a separating axis.
double largest_edge_gap(const std::vector<Eigen::Vector2d>& a,
                        const std::vector<Eigen::Vector2d>& b) {
  double best = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Eigen::Vector2d e = a[(i + 1) % a.size()] - a[i];
    const double len = e.norm();
    if (len == 0) continue;
    const Eigen::Vector2d n(e.y() / len, -e.x() / len);  // outward for a counter-clockwise hull
    // Every vertex of a convex `a` lies on or behind its edge line.
    const double a_max = n.dot(a[i]);
    double b_min = std::numeric_limits<double>::infinity();
    for (const Eigen::Vector2d& p : b) b_min = std::min(b_min, n.dot(p));
    best = std::max(best, b_min - a_max);
  }
  return best;
}

// SAT with a margin: some edge normal of either hull separates them by at least `clearance`.
bool separated(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b,
               double clearance) {
  return largest_edge_gap(a, b) >= clearance || largest_edge_gap(b, a) >= clearance;
}

void check_options(const ComposeOptions& o, const std::vector<std::string>& known) {
  auto bad = [](const std::string& what) { throw InvalidInput("compose_scene: " + what); };
  if (o.object_count < 0) bad("object_count " + std::to_string(o.object_count) + ", expected >= 0");
  for (std::size_t i = 0; i < o.categories.size(); ++i) {
    if (std::find(known.begin(), known.end(), o.categories[i]) == known.end()) {
      bad("unknown category '" + o.categories[i] + "' (known: " + join_names(known) + ")");
    }
    for (std::size_t k = 0; k < i; ++k)
      if (o.categories[k] == o.categories[i])
        bad("category '" + o.categories[i] + "' listed twice");
  }
  if (!std::isfinite(o.clearance) || o.clearance < 0) bad("clearance must be a finite number >= 0");
  if (!std::isfinite(o.edge_margin) || o.edge_margin < 0)
    bad("edge_margin must be a finite number >= 0");
  if (o.max_tries < 1) bad("max_tries must be >= 1");
}

}  // namespace

Scene compose_scene(const ComposeOptions& options) {
  const std::vector<std::string> known = synth_categories();
  check_options(options, known);
  Scene scene;
  scene.seed = options.seed;
  scene.table = options.table;
  scene.scan_path = options.scan_path;
  validate_scene(scene, "compose_scene");  // the table and scan path

  // A seeded shuffle (Fisher-Yates) of the category list, taken round-robin.
  std::vector<std::string> categories = options.categories.empty() ? known : options.categories;
  SplitMix64 shuffle(options.seed, 0);
  for (std::size_t i = categories.size(); i > 1; --i)
    std::swap(categories[i - 1], categories[shuffle.below(std::uint32_t(i))]);

  const Eigen::Vector2d half = options.table.size / 2;
  const double m = options.edge_margin;
  std::vector<std::vector<Eigen::Vector2d>> placed;  // footprints in W
  std::map<std::string, int> per_category;
  for (int i = 0; i < options.object_count; ++i) {
    SceneObject o;
    o.family = categories[std::size_t(i) % categories.size()];
    o.category = o.family;
    o.seed = SplitMix64(options.seed, std::uint64_t(i) + 1).next();
    o.name = o.family + "_" + std::to_string(per_category[o.family]++);
    o.parts = synth_parts(o.family);

    const TriMesh mesh = make_synth_object(o.family, o.seed);
    std::vector<Eigen::Vector2d> xy;
    xy.reserve(mesh.vertices.size());
    double min_z = std::numeric_limits<double>::infinity();
    for (const Eigen::Vector3f& p : mesh.vertices) {
      xy.emplace_back(double(p.x()), double(p.y()));
      min_z = std::min(min_z, double(p.z()));
    }
    const std::vector<Eigen::Vector2d> hull_O = convex_hull_2d(std::move(xy));

    SplitMix64 rng(options.seed, (std::uint64_t(1) << 32) + std::uint64_t(i));
    bool done = false;
    for (int attempt = 0; attempt < options.max_tries && !done; ++attempt) {
      const double yaw = rng.uniform(0.0, 2 * std::numbers::pi);
      const Eigen::Rotation2Dd R(yaw);
      std::vector<Eigen::Vector2d> hull(hull_O.size());
      Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
      Eigen::Vector2d hi = -lo;
      for (std::size_t k = 0; k < hull_O.size(); ++k) {
        hull[k] = R * hull_O[k];
        lo = lo.cwiseMin(hull[k]);
        hi = hi.cwiseMax(hull[k]);
      }
      // Translations t with every hull point inside [-half + m, half - m].
      const Eigen::Vector2d t_lo = -half.array() + m - lo.array();
      const Eigen::Vector2d t_hi = half.array() - m - hi.array();
      const double tx = rng.uniform(t_lo.x(), t_hi.x());
      const double ty = rng.uniform(t_lo.y(), t_hi.y());
      if (t_lo.x() > t_hi.x() || t_lo.y() > t_hi.y()) continue;  // too big at this yaw
      for (Eigen::Vector2d& p : hull) p += Eigen::Vector2d(tx, ty);
      bool free = true;
      for (const auto& other : placed)
        if (!separated(hull, other, options.clearance)) {
          free = false;
          break;
        }
      if (!free) continue;
      o.X_WO = Eigen::Isometry3d::Identity();
      o.X_WO.translation() = Eigen::Vector3d(tx, ty, options.table.height - min_z);
      o.X_WO.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      placed.push_back(std::move(hull));
      done = true;
    }
    if (!done)
      throw NoSolution("compose_scene: placed " + std::to_string(i) + " of " +
                       std::to_string(options.object_count) + " objects (seed " +
                       std::to_string(options.seed) + "): object " + std::to_string(i) + " (" +
                       o.family + ") found no free spot on the " + metres(options.table.size.x()) +
                       " x " + metres(options.table.size.y()) + " m table in " +
                       std::to_string(options.max_tries) +
                       " tries; use a bigger table, fewer objects or a smaller clearance");
    scene.objects.push_back(std::move(o));
  }
  return scene;
}

}  // namespace partgrasp
