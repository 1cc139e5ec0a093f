// GPD-like grasp sampling without a learned classifier (docs/grasping.md).
#include "partgrasp/pipeline/grasp/grasp_candidates.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numeric>
#include <span>
#include <sstream>
#include <string>
#include <unordered_map>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <Eigen/Eigenvalues>

#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/random.hpp"
#include "partgrasp/engine/stopwatch.hpp"
#include "partgrasp/pipeline/perception/occupancy_map.hpp"

namespace partgrasp {

namespace {

constexpr double kPi = 3.14159265358979323846;

// A uniform grid hash over a cloud's surfel centres: the acceleration structure for the box
// and neighbourhood queries. Points of a cell keep ascending index order and cells are visited
// in a fixed order, so every query reports its points in the same order on every run.
class PointGrid {
 public:
  PointGrid(std::span<const float> positions, double cell) : cell_(cell) {
    const std::size_t n = positions.size() / 3;
    std::vector<std::pair<std::uint64_t, int>> keyed(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d p(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]);
      keyed[i] = {key(cell_of(p)), static_cast<int>(i)};
    }
    std::sort(keyed.begin(), keyed.end());
    order_.resize(n);
    for (std::size_t i = 0; i < n; ++i) order_[i] = keyed[i].second;
    for (std::size_t i = 0; i < n;) {
      std::size_t j = i;
      while (j < n && keyed[j].first == keyed[i].first) ++j;
      cells_.emplace(keyed[i].first, std::pair<int, int>(int(i), int(j)));
      i = j;
    }
  }

  // Calls visit(index) for every point in the cells that overlap [lo, hi].
  template <class Visit>
  void for_each_near(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, Visit&& visit) const {
    const Eigen::Vector3i a = cell_of(lo), b = cell_of(hi);
    for (int z = a.z(); z <= b.z(); ++z)
      for (int y = a.y(); y <= b.y(); ++y)
        for (int x = a.x(); x <= b.x(); ++x) {
          const auto it = cells_.find(key({x, y, z}));
          if (it == cells_.end()) continue;
          for (int k = it->second.first; k < it->second.second; ++k) visit(order_[std::size_t(k)]);
        }
  }

 private:
  Eigen::Vector3i cell_of(const Eigen::Vector3d& p) const {
    return (p / cell_).array().floor().cast<int>();
  }
  // 21 bits per axis: ±10 km at 1 cm cells, far beyond any table scene.
  static std::uint64_t key(const Eigen::Vector3i& c) {
    constexpr std::int64_t offset = 1 << 20;
    const auto part = [&](int v) { return std::uint64_t(std::int64_t(v) + offset) & 0x1FFFFFu; };
    return (part(c.z()) << 42) | (part(c.y()) << 21) | part(c.x());
  }

  double cell_;
  std::vector<int> order_;
  std::unordered_map<std::uint64_t, std::pair<int, int>> cells_;
};

Eigen::Vector3d position_of(const SurfelCloud& cloud, int i) {
  return cloud.position(std::size_t(i)).cast<double>();
}

void require(bool ok, const std::string& field, double value, const char* expected) {
  if (ok) return;
  std::ostringstream message;
  message << "GraspOptions." << field << ": " << value << ", expected " << expected;
  throw InvalidInput(message.str());
}

void validate_options(const GraspOptions& o) {
  o.gripper.validate();
  require(o.seeds >= 1, "seeds", o.seeds, ">= 1");
  require(std::isfinite(o.frame_radius) && o.frame_radius > 0, "frame_radius", o.frame_radius,
          "a finite value > 0");
  require(o.rotations >= 1, "rotations", o.rotations, ">= 1");
  require(!o.tilts.empty(), "tilts", 0, "at least one angle");
  for (std::size_t i = 0; i < o.tilts.size(); ++i)
    require(std::isfinite(o.tilts[i]) && std::abs(o.tilts[i]) < 0.5 * kPi,
            "tilts[" + std::to_string(i) + "]", o.tilts[i], "finite, |tilt| < pi/2");
  require(!o.offsets.empty(), "offsets", 0, "at least one offset");
  for (std::size_t i = 0; i < o.offsets.size(); ++i)
    require(std::isfinite(o.offsets[i]), "offsets[" + std::to_string(i) + "]", o.offsets[i],
            "a finite value");
  require(!o.opening_fractions.empty(), "opening_fractions", 0, "at least one fraction");
  for (std::size_t i = 0; i < o.opening_fractions.size(); ++i)
    require(o.opening_fractions[i] > 0 && o.opening_fractions[i] <= 1,
            "opening_fractions[" + std::to_string(i) + "]", o.opening_fractions[i], "in (0, 1]");
  require(std::isfinite(o.standoff) && o.standoff >= 0, "standoff", o.standoff, ">= 0");
  require(std::isfinite(o.backoff) && o.backoff >= 0, "backoff", o.backoff, ">= 0");
  require(o.min_points >= 1, "min_points", o.min_points, ">= 1");
  require(o.min_part_fraction >= 0 && o.min_part_fraction <= 1, "min_part_fraction",
          o.min_part_fraction, "in [0, 1]");
  require(std::isfinite(o.friction) && o.friction > 0, "friction", o.friction, "> 0");
  require(std::isfinite(o.contact_band) && o.contact_band >= 0, "contact_band", o.contact_band,
          ">= 0");
  require(std::isfinite(o.own_point_distance) && o.own_point_distance >= 0, "own_point_distance",
          o.own_point_distance, ">= 0");
  for (const auto& [name, w] :
       {std::pair<const char*, double>{"weight_antipodal", o.weight_antipodal},
        {"weight_part", o.weight_part},
        {"weight_centring", o.weight_centring},
        {"weight_from_above", o.weight_from_above}})
    require(std::isfinite(w) && w >= 0, name, w, "a finite value >= 0");
  require(o.up_W.allFinite() && o.up_W.norm() > 1e-9, "up_W", o.up_W.norm(),
          "a finite, non-zero vector");
  require(std::isfinite(o.dedup_distance) && o.dedup_distance >= 0, "dedup_distance",
          o.dedup_distance, ">= 0");
  require(std::isfinite(o.dedup_angle) && o.dedup_angle >= 0, "dedup_angle", o.dedup_angle, ">= 0");
  require(o.max_grasps >= 0, "max_grasps", o.max_grasps, ">= 0");
}

// The seeds: all l* points when there are at most `count`, else `count` distinct ones drawn by
// a partial Fisher-Yates shuffle, returned in ascending index order.
std::vector<int> draw_seeds(std::vector<int> part_points, int count, std::uint64_t seed) {
  if (int(part_points.size()) <= count) return part_points;
  SplitMix64 rng(seed);
  for (int i = 0; i < count; ++i) {
    const std::uint32_t left = static_cast<std::uint32_t>(part_points.size()) - std::uint32_t(i);
    std::swap(part_points[std::size_t(i)], part_points[std::size_t(i) + rng.below(left)]);
  }
  part_points.resize(std::size_t(count));
  std::sort(part_points.begin(), part_points.end());
  return part_points;
}

// A point near the seed, in world coordinates, with what the tests need.
struct LocalPoint {
  Eigen::Vector3d p_W;
  Eigen::Vector3d n_W;
  double radius;  // the surfel disc's
  int label;
  int index;
};

struct Context {
  const SurfelCloud& target;
  const SurfelCloud& scene;
  const OccupancyMap* octree;
  const GraspOptions& options;
  int label;
  const PointGrid& target_grid;
  const PointGrid& scene_grid;
  double gather_radius;
};

struct SeedResult {
  std::vector<GraspCandidate> grasps;
  GraspStats stats;
};

// The seed's frame: outward normal n (mean of the neighbours' normals) and the curvature axis a
// (the direction the normals vary least along: the eigenvector of Σ n nᵀ with the smallest
// eigenvalue, made orthogonal to n). On a flat patch a is arbitrary, which the rotations about
// the approach axis cover.
std::pair<Eigen::Vector3d, Eigen::Vector3d> seed_frame(const Context& c, int seed) {
  const Eigen::Vector3d p = position_of(c.target, seed);
  const double r = c.options.frame_radius;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  c.target_grid.for_each_near((p.array() - r).matrix(), (p.array() + r).matrix(), [&](int j) {
    if ((position_of(c.target, j) - p).squaredNorm() > r * r) return;
    const Eigen::Vector3d n = c.target.normal(std::size_t(j)).cast<double>();
    sum += n;
    scatter += n * n.transpose();
  });
  Eigen::Vector3d n = c.target.normal(std::size_t(seed)).cast<double>();
  if (sum.norm() > 1e-6) n = sum.normalized();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
  Eigen::Vector3d a = eig.eigenvectors().col(0);
  a -= a.dot(n) * n;
  if (a.norm() < 1e-6) a = n.unitOrthogonal();
  return {n, a.normalized()};
}

// Every sample point of a box on a grid of at most `step` spacing (faces included) in the
// octree: false when one is not free.
bool box_is_free(const OccupancyMap& octree, const Eigen::Isometry3d& X_WG, const GripperBox& box,
                 double step) {
  const Eigen::Vector3d extent = box.max_G - box.min_G;
  Eigen::Vector3i count;
  for (int k = 0; k < 3; ++k)
    count[k] = std::max(2, static_cast<int>(std::ceil(extent[k] / step)) + 1);
  for (int i = 0; i < count.x(); ++i)
    for (int j = 0; j < count.y(); ++j)
      for (int k = 0; k < count.z(); ++k) {
        const Eigen::Vector3d f(double(i) / (count.x() - 1), double(j) / (count.y() - 1),
                                double(k) / (count.z() - 1));
        const Eigen::Vector3d p_G = box.min_G + extent.cwiseProduct(f);
        if (octree.state((X_WG * p_G).cast<float>()) != VoxelState::free) return false;
      }
  return true;
}

// A local point in the frame of one hand orientation R_WG, relative to the seed:
// q = R_WGᵀ (p_W - seed_W); n_q likewise. A hand offset along x only shifts q.x.
struct FramePoint {
  Eigen::Vector3d q;
  Eigen::Vector3d n_q;
  // The disc's half extents along the hand's axes plus the clearance: a disc of radius r and unit
  // normal n reaches r·√(1 − (n·e)²) along a unit axis e (its exact bounding box), so a finger
  // may slide past a surface facing it as close as the clearance, not the disc radius.
  Eigen::Vector3d inflate_q;
  int label;
  int index;  // into its cloud
  int local;  // into the seed's gathered points (to_frame's input)
};

// The local points a hand of orientation R_WG might touch: those whose |q.y| is within the
// hand's half height (palm or finger, whichever is larger) and |q.x| within its half width
// (plus the largest offset) plus their reach (radius + clearance, a bound in any direction).
// The others can neither collide nor lie in the closing region, whatever the slide, offset or
// opening.
void to_frame(std::span<const LocalPoint> points, const Eigen::Matrix3d& R_GW,
              const Eigen::Vector3d& seed_W, double half_width, double half_height,
              double clearance, std::vector<FramePoint>& out) {
  out.clear();
  for (std::size_t k = 0; k < points.size(); ++k) {
    const LocalPoint& p = points[k];
    const Eigen::Vector3d d = p.p_W - seed_W;
    const double bound = p.radius + clearance;
    if (std::abs(R_GW.row(1).dot(d)) > half_height + bound) continue;
    if (std::abs(R_GW.row(0).dot(d)) > half_width + bound) continue;
    const Eigen::Vector3d n_q = R_GW * p.n_W;
    const Eigen::Vector3d reach =
        (Eigen::Vector3d::Ones() - n_q.cwiseAbs2()).cwiseMax(0.0).cwiseSqrt() * p.radius;
    out.push_back(
        {R_GW * d, n_q, reach + Eigen::Vector3d::Constant(clearance), p.label, p.index, int(k)});
  }
}

// Whether scene point `index` is the target's own: a target point lies within
// own_point_distance of it.
bool is_own_point(const Context& c, int index) {
  const Eigen::Vector3d p_W = position_of(c.scene, index);
  const double d = c.options.own_point_distance;
  bool own = false;
  c.target_grid.for_each_near((p_W.array() - d).matrix(), (p_W.array() + d).matrix(), [&](int j) {
    if (!own && (position_of(c.target, j) - p_W).squaredNorm() <= d * d) own = true;
  });
  return own;
}

// One hand: orientation R_WG (columns x, y, z), offset by `offset` along x from the seed,
// sliding along z, opened to `opening`. `scene_points` and `target_points` are in this
// orientation's frame (to_frame). `own_scene_points` memoises is_own_point per gathered scene
// point for all the seed's hands (-1: not known yet). Appends the hand to `out` when it passes
// every test.
void evaluate_hand(const Context& c, const Eigen::Matrix3d& R_WG, const Eigen::Vector3d& seed_W,
                   double offset, double opening, int seed,
                   std::span<const FramePoint> scene_points,
                   std::span<const FramePoint> target_points,
                   std::span<std::int8_t> own_scene_points, SeedResult& out) {
  const GraspOptions& o = c.options;
  const ParallelJawGripper& g = o.gripper;
  ++out.stats.candidates;
  const HandBoxes hand = g.boxes(opening);
  const GripperBox* solid[3] = {&hand.fingers[0], &hand.fingers[1], &hand.palm};
  const double half_depth = 0.5 * g.finger_depth;
  // The hand origin slides along z: origin = seed + offset x + t z. t_min puts the fingertips
  // `standoff` in front of the seed, t_max puts the seed on the palm's face.
  const double t_min = -half_depth - o.standoff;
  const double t_max = half_depth;
  const Eigen::Vector3d shift(offset, 0.0, 0.0);

  // Approach until contact, exactly: a point at q (hand coordinates at t = 0) lies in box B
  // when its x and y are inside B and t lies in [q.z - B.max.z, q.z - B.min.z] (all grown by
  // the point's inflation).
  double t_contact = std::numeric_limits<double>::infinity();
  bool start_collides = false;
  const auto sweep = [&](std::span<const FramePoint> points) {
    for (const FramePoint& point : points) {
      const double x = point.q.x() - offset, y = point.q.y(), z = point.q.z();
      const Eigen::Vector3d& e = point.inflate_q;
      for (const GripperBox* box : solid) {
        if (x < box->min_G.x() - e.x() || x > box->max_G.x() + e.x()) continue;
        if (y < box->min_G.y() - e.y() || y > box->max_G.y() + e.y()) continue;
        const double t_enter = z - box->max_G.z() - e.z();
        const double t_leave = z - box->min_G.z() + e.z();
        if (t_leave < t_min) continue;  // behind the hand at the start: never swept
        if (t_enter <= t_min) {
          start_collides = true;
          return;
        }
        t_contact = std::min(t_contact, t_enter);
      }
    }
  };
  sweep(scene_points);
  if (!start_collides) sweep(target_points);
  if (start_collides) {
    ++out.stats.start_in_collision;
    return;
  }
  if (t_contact - o.backoff < t_min) {
    ++out.stats.no_room;
    return;
  }
  const bool stopped = t_contact - o.backoff < t_max;
  const double t = stopped ? t_contact - o.backoff : t_max;
  const Eigen::Vector3d origin_G0(offset, 0.0, t);  // the hand origin at t, in the t = 0 frame

  // What lies between the fingers.
  int points = 0, part_points = 0;
  double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo;
  std::vector<std::pair<double, int>> in_region;  // (x, position in target_points)
  for (std::size_t k = 0; k < target_points.size(); ++k) {
    const Eigen::Vector3d p_G = target_points[k].q - origin_G0;
    if (!hand.closing.contains(p_G)) continue;
    ++points;
    if (target_points[k].label == c.label) ++part_points;
    x_lo = std::min(x_lo, p_G.x());
    x_hi = std::max(x_hi, p_G.x());
    in_region.emplace_back(p_G.x(), int(k));
  }
  if (points < o.min_points) {
    ++out.stats.too_few_points;
    return;
  }
  const double part_fraction = double(part_points) / points;
  if (part_fraction < o.min_part_fraction) {
    ++out.stats.off_part;
    return;
  }
  // Another object's points between the fingers would be squeezed too.
  for (const FramePoint& point : scene_points) {
    if (!hand.closing.contains(point.q - origin_G0)) continue;
    std::int8_t& own = own_scene_points[std::size_t(point.local)];
    if (own < 0) own = is_own_point(c, point.index) ? 1 : 0;
    if (own == 0) {
      ++out.stats.foreign_points;
      return;
    }
  }
  const double width = x_hi - x_lo;
  if (width > opening - 2.0 * g.clearance) {
    ++out.stats.too_wide;
    return;
  }
  // Antipodal contacts: among the points within contact_band of the outermost one on each side,
  // the one whose outward normal is best aligned with that side's axis (-x for the finger at -x).
  const double cos_cone = 1.0 / std::sqrt(1.0 + o.friction * o.friction);  // cos(atan μ)
  int contact[2] = {-1, -1};
  double best_cos[2] = {-2.0, -2.0};
  for (const auto& [x, k] : in_region) {
    const Eigen::Vector3d& n_G = target_points[std::size_t(k)].n_q;
    if (x <= x_lo + o.contact_band && -n_G.x() > best_cos[0]) {
      best_cos[0] = -n_G.x();
      contact[0] = k;
    }
    if (x >= x_hi - o.contact_band && n_G.x() > best_cos[1]) {
      best_cos[1] = n_G.x();
      contact[1] = k;
    }
  }
  if (best_cos[0] < cos_cone || best_cos[1] < cos_cone) {
    ++out.stats.not_antipodal;
    return;
  }
  const FramePoint& contact_lo = target_points[std::size_t(contact[0])];
  const FramePoint& contact_hi = target_points[std::size_t(contact[1])];
  if (o.contacts_on_part && (contact_lo.label != c.label || contact_hi.label != c.label)) {
    ++out.stats.off_part;
    return;
  }

  Eigen::Isometry3d X_WG = Eigen::Isometry3d::Identity();
  X_WG.linear() = R_WG;
  X_WG.translation() = seed_W + R_WG * origin_G0;
  if (c.octree != nullptr) {
    const double step = 0.5 * c.octree->resolution();  // at most half a voxel apart
    for (const GripperBox* box : solid)
      if (!box_is_free(*c.octree, X_WG, *box, step)) {
        ++out.stats.octree_blocked;
        return;
      }
  }

  GraspCandidate grasp;
  grasp.X_WG = X_WG;
  grasp.width = width;
  grasp.contact_W[0] = position_of(c.target, contact_lo.index);
  grasp.contact_W[1] = position_of(c.target, contact_hi.index);
  grasp.points_in_closing_region = points;
  grasp.part_points_in_closing_region = part_points;
  GraspDiagnostics& d = grasp.diagnostics;
  d.seed_surfel = seed;
  d.contact_surfel[0] = contact_lo.index;
  d.contact_surfel[1] = contact_hi.index;
  d.opening = opening;
  d.approach_travel = t - t_min;
  d.stopped_by_contact = stopped;
  d.antipodal = (std::min(best_cos[0], best_cos[1]) - cos_cone) / (1.0 - cos_cone);
  d.part_fraction = part_fraction;
  d.centring = std::clamp(1.0 - std::abs(0.5 * (x_lo + x_hi)) / (0.5 * opening), 0.0, 1.0);
  d.from_above = std::max(0.0, -R_WG.col(2).dot(o.up_W.normalized()));
  grasp.score = o.weight_antipodal * d.antipodal + o.weight_part * d.part_fraction +
                o.weight_centring * d.centring + o.weight_from_above * d.from_above;
  out.grasps.push_back(grasp);
  ++out.stats.accepted;
}

SeedResult grasps_from_seed(const Context& c, int seed) {
  SeedResult out;
  const GraspOptions& o = c.options;
  const Eigen::Vector3d p_W = position_of(c.target, seed);

  // Everything the hand can reach from this seed, gathered once for all its candidates.
  std::vector<LocalPoint> scene_points, target_points;
  const double R = c.gather_radius;
  const auto gather = [&](const SurfelCloud& cloud, const PointGrid& grid,
                          std::vector<LocalPoint>& points) {
    grid.for_each_near((p_W.array() - R).matrix(), (p_W.array() + R).matrix(), [&](int j) {
      const Eigen::Vector3d q = position_of(cloud, j);
      if ((q - p_W).squaredNorm() > R * R) return;
      points.push_back({q, cloud.normal(std::size_t(j)).cast<double>(),
                        double(cloud.radii[std::size_t(j)]),
                        cloud.has_labels() ? cloud.labels[std::size_t(j)] : -1, j});
    });
  };
  gather(c.scene, c.scene_grid, scene_points);
  gather(c.target, c.target_grid, target_points);

  const double half_height = 0.5 * std::max(o.gripper.palm_height, o.gripper.finger_height);
  double max_offset = 0.0;
  for (const double v : o.offsets) max_offset = std::max(max_offset, std::abs(v));
  const double half_width =
      0.5 * std::max(o.gripper.palm_width, o.gripper.max_aperture + 2.0 * o.gripper.finger_width) +
      max_offset;
  std::vector<FramePoint> scene_frame, target_frame;
  std::vector<std::int8_t> own_scene_points(scene_points.size(), -1);
  const auto [n, a] = seed_frame(c, seed);
  for (const double tilt : o.tilts) {
    const Eigen::Vector3d z = Eigen::AngleAxisd(tilt, a) * (-n);
    const Eigen::Vector3d x0 = z.cross(a).normalized();
    for (int r = 0; r < o.rotations; ++r) {
      const double angle = kPi * r / o.rotations;
      const Eigen::Vector3d x = Eigen::AngleAxisd(angle, z) * x0;
      Eigen::Matrix3d R_WG;
      R_WG.col(0) = x;
      R_WG.col(1) = z.cross(x);
      R_WG.col(2) = z;
      const Eigen::Matrix3d R_GW = R_WG.transpose();
      to_frame(scene_points, R_GW, p_W, half_width, half_height, o.gripper.clearance, scene_frame);
      to_frame(target_points, R_GW, p_W, half_width, half_height, o.gripper.clearance,
               target_frame);
      for (const double offset : o.offsets)
        for (const double fraction : o.opening_fractions)
          evaluate_hand(c, R_WG, p_W, offset, fraction * o.gripper.max_aperture, seed, scene_frame,
                        target_frame, own_scene_points, out);
    }
  }
  return out;
}

void add_stats(GraspStats& total, const GraspStats& s) {
  total.candidates += s.candidates;
  total.start_in_collision += s.start_in_collision;
  total.no_room += s.no_room;
  total.too_few_points += s.too_few_points;
  total.off_part += s.off_part;
  total.too_wide += s.too_wide;
  total.foreign_points += s.foreign_points;
  total.not_antipodal += s.not_antipodal;
  total.octree_blocked += s.octree_blocked;
  total.accepted += s.accepted;
}

bool is_duplicate(const GraspCandidate& a, const GraspCandidate& b, double distance,
                  double cos_angle) {
  if ((a.X_WG.translation() - b.X_WG.translation()).norm() > distance) return false;
  const Eigen::Matrix3d& Ra = a.X_WG.linear();
  const Eigen::Matrix3d& Rb = b.X_WG.linear();
  return Ra.col(2).dot(Rb.col(2)) >= cos_angle && std::abs(Ra.col(0).dot(Rb.col(0))) >= cos_angle;
}

}  // namespace

std::vector<GraspCandidate> generate_grasps(const SurfelCloud& target, int target_label,
                                            const SurfelCloud& scene, const OccupancyMap* octree,
                                            const GraspOptions& options, GraspStats* stats) {
  const auto start = std::chrono::steady_clock::now();
  validate_options(options);
  validate(target, "target");
  validate(scene, "scene");
  if (!target.has_labels()) throw InvalidInput("target: has no labels, expected labelled surfels");
  if (target_label < 0 || (!target.label_set.empty() && target_label >= target.label_set.size())) {
    std::ostringstream message;
    message << "target_label: " << target_label << ", expected in [0, "
            << (target.label_set.empty() ? std::string("...")
                                         : std::to_string(target.label_set.size()))
            << ")";
    throw InvalidInput(message.str());
  }

  std::vector<int> part_points;
  for (std::size_t i = 0; i < target.size(); ++i)
    if (target.labels[i] == target_label) part_points.push_back(int(i));
  GraspStats total;
  std::vector<GraspCandidate> grasps;
  if (!part_points.empty()) {
    const std::vector<int> seeds = draw_seeds(std::move(part_points), options.seeds, options.seed);

    // How far a hand sliding from any seed can reach: its farthest corner, the slide, the
    // largest offset and the largest surfel inflation.
    const ParallelJawGripper& g = options.gripper;
    const HandBoxes open = g.boxes(g.max_aperture);
    double corner = 0.0;
    for (const GripperBox* box : {&open.fingers[0], &open.fingers[1], &open.palm})
      corner = std::max({corner, box->min_G.norm(), box->max_G.norm(),
                         Eigen::Vector3d(box->max_G.x(), box->max_G.y(), box->min_G.z()).norm()});
    double offset = 0.0;
    for (const double v : options.offsets) offset = std::max(offset, std::abs(v));
    float max_radius = 0.f;
    for (const float r : scene.radii) max_radius = std::max(max_radius, r);
    for (const float r : target.radii) max_radius = std::max(max_radius, r);
    const double slide = 0.5 * g.finger_depth + options.standoff;
    const double gather_radius = corner + slide + offset + max_radius + g.clearance;

    const double cell = 0.02;
    const PointGrid target_grid(target.positions, cell);
    const PointGrid scene_grid(scene.positions, cell);
    const Context context{target,       scene,       octree,     options,
                          target_label, target_grid, scene_grid, gather_radius};
    std::vector<SeedResult> per_seed(seeds.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, seeds.size()),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                        for (std::size_t i = range.begin(); i != range.end(); ++i)
                          per_seed[i] = grasps_from_seed(context, seeds[i]);
                      });
    // Merged in seed order, then a stable sort: the ranking is the same on any thread count.
    for (SeedResult& s : per_seed) {
      add_stats(total, s.stats);
      grasps.insert(grasps.end(), s.grasps.begin(), s.grasps.end());
    }
    std::stable_sort(
        grasps.begin(), grasps.end(),
        [](const GraspCandidate& a, const GraspCandidate& b) { return a.score > b.score; });
    std::vector<GraspCandidate> kept;
    const double cos_angle = std::cos(options.dedup_angle);
    for (const GraspCandidate& grasp : grasps) {
      if (options.max_grasps > 0 && int(kept.size()) >= options.max_grasps) break;
      bool duplicate = false;
      for (const GraspCandidate& other : kept)
        if (is_duplicate(grasp, other, options.dedup_distance, cos_angle)) {
          duplicate = true;
          break;
        }
      if (duplicate)
        ++total.duplicates;
      else
        kept.push_back(grasp);
    }
    grasps = std::move(kept);
  }
  total.seconds = seconds_since(start);
  if (stats != nullptr) *stats = total;
  return grasps;
}

}  // namespace partgrasp
