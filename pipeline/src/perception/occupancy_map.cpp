#include "partgrasp/pipeline/perception/occupancy_map.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <iterator>
#include <ostream>
#include <sstream>
#include <string>
#include <string_view>

#include <octomap/OcTree.h>
#include <octomap/octomap.h>
#include <tbb/parallel_for.h>

#include "partgrasp/engine/atomic_file.hpp"
#include "partgrasp/engine/error.hpp"
#include "partgrasp/engine/file_bytes.hpp"

namespace partgrasp {
namespace {

// OctoMap's fixed tree depth and key offset: key = floor(coord / res) + 32768.
constexpr int kTreeDepth = 16;
constexpr int kKeyOffset = 32768;
constexpr int kKeyMax = 65535;

// Keys packed into one integer so that a frame's updates can be sorted and deduplicated
// cheaply; the order (z, y, x) also fixes the order in which the tree is updated.
using KeyCode = std::uint64_t;

KeyCode pack(const octomap::OcTreeKey& k) {
  return (KeyCode(k[2]) << 32) | (KeyCode(k[1]) << 16) | KeyCode(k[0]);
}
octomap::OcTreeKey unpack(KeyCode c) {
  return octomap::OcTreeKey(octomap::key_type(c & 0xffff), octomap::key_type((c >> 16) & 0xffff),
                            octomap::key_type((c >> 32) & 0xffff));
}

// Inclusive key ranges per axis (a box of keys).
struct KeyBox {
  std::array<int, 3> lo{0, 0, 0};
  std::array<int, 3> hi{kKeyMax, kKeyMax, kKeyMax};
  bool contains(const octomap::OcTreeKey& k) const {
    for (int a = 0; a < 3; ++a)
      if (int(k[a]) < lo[a] || int(k[a]) > hi[a]) return false;
    return true;
  }
  bool empty() const { return lo[0] > hi[0] || lo[1] > hi[1] || lo[2] > hi[2]; }
};

void check_box(const WorldBox& box, const char* what) {
  if (!box.min_W.allFinite() || !box.max_W.allFinite())
    throw InvalidInput(std::string(what) + ": corners must be finite");
  for (int a = 0; a < 3; ++a)
    if (box.min_W[a] > box.max_W[a])
      throw InvalidInput(std::string(what) + ": min[" + std::to_string(a) +
                         "] = " + std::to_string(box.min_W[a]) + " > max[" + std::to_string(a) +
                         "] = " + std::to_string(box.max_W[a]) + ", expected min <= max");
}

// The keys of the voxels whose centre (i + 0.5)·res lies in the box, clamped to the tree.
KeyBox keys_of_centres_in(const WorldBox& box, double res) {
  KeyBox kb;
  for (int a = 0; a < 3; ++a) {
    const double lo = std::ceil(double(box.min_W[a]) / res - 0.5);
    const double hi = std::floor(double(box.max_W[a]) / res - 0.5);
    kb.lo[a] = int(std::clamp(lo + kKeyOffset, 0.0, double(kKeyMax) + 1));
    kb.hi[a] = int(std::clamp(hi + kKeyOffset, -1.0, double(kKeyMax)));
  }
  return kb;
}

// The part [t0, t1] of the segment from + t (to - from), t in [0, 1], inside the box
// [lo, hi] (slab test); false when it misses.
bool clip_segment(const Eigen::Vector3d& from, const Eigen::Vector3d& to, const Eigen::Vector3d& lo,
                  const Eigen::Vector3d& hi, double& t0, double& t1) {
  t0 = 0.0;
  t1 = 1.0;
  const Eigen::Vector3d d = to - from;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-15) {
      if (from[a] < lo[a] || from[a] > hi[a]) return false;
      continue;
    }
    double ta = (lo[a] - from[a]) / d[a];
    double tb = (hi[a] - from[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

// One frame's effect on the tree: sorted, unique, disjoint key sets (a voxel both hit and
// crossed in one frame counts as hit, as in OctoMap's computeUpdate).
struct FrameUpdate {
  std::vector<KeyCode> free, occupied;
};

struct Ray {
  Eigen::Vector3d end_W;
  bool hit;  // end is a return (occupied); false: free space up to end
};

void sort_unique(std::vector<KeyCode>& v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}

void check_insert_options(const InsertOptions& o) {
  if (o.stride < 1)
    throw InvalidInput("InsertOptions.stride: " + std::to_string(o.stride) + ", expected >= 1");
  if (!std::isfinite(o.max_range) || o.max_range <= 0.f)
    throw InvalidInput("InsertOptions.max_range: " + std::to_string(o.max_range) +
                       ", expected a finite value > 0");
}

void check_frame(const DepthFrame& frame, std::size_t index) {
  const std::string name = "depth frame " + std::to_string(index);
  const Intrinsics& K = frame.camera.K;
  if (K.width <= 0 || K.height <= 0 || !(K.fx > 0.f) || !(K.fy > 0.f) || !std::isfinite(K.fx) ||
      !std::isfinite(K.fy) || !std::isfinite(K.cx) || !std::isfinite(K.cy))
    throw InvalidInput(name + ": intrinsics must have positive size and focal lengths");
  if (frame.depth.size() != frame.pixels())
    throw InvalidInput(name + ": depth has " + std::to_string(frame.depth.size()) +
                       " values, expected W*H = " + std::to_string(frame.pixels()));
  if (!frame.camera.X_WC.matrix().allFinite())
    throw InvalidInput(name + ": camera pose X_WC is not finite");
}

}  // namespace

struct OccupancyMap::Impl {
  OccupancyMapOptions options;
  std::unique_ptr<octomap::OcTree> tree;
  KeyBox workspace_keys;  // every key when there is no workspace
  // The region the workspace voxels cover, for clipping rays (a little wider than the voxels so
  // that rounding never drops a boundary voxel; the key test decides membership).
  Eigen::Vector3d clip_lo, clip_hi;

  explicit Impl(const OccupancyMapOptions& o) : options(o) {
    if (!std::isfinite(o.resolution) || o.resolution <= 0.f)
      throw InvalidInput("OccupancyMapOptions.resolution: " + std::to_string(o.resolution) +
                         " m, expected a finite value > 0");
    tree = std::make_unique<octomap::OcTree>(double(o.resolution));
    const double res = tree->getResolution();
    if (o.workspace_W) {
      check_box(*o.workspace_W, "OccupancyMapOptions.workspace_W");
      workspace_keys = keys_of_centres_in(*o.workspace_W, res);
    }
    for (int a = 0; a < 3; ++a) {
      clip_lo[a] = (workspace_keys.lo[a] - kKeyOffset) * res - 1e-3 * res;
      clip_hi[a] = (workspace_keys.hi[a] + 1 - kKeyOffset) * res + 1e-3 * res;
    }
  }

  double res() const { return tree->getResolution(); }

  // Calls emit(key) for the workspace keys the segment from -> to crosses (its last voxel
  // excluded unless the segment was clipped short of it, since then the ray goes on through it).
  template <class Emit>
  void add_free_keys(const Eigen::Vector3d& from, const Eigen::Vector3d& to,
                     octomap::KeyRay& keyray, Emit&& emit) const {
    double t0 = 0.0, t1 = 1.0;
    if (!clip_segment(from, to, clip_lo, clip_hi, t0, t1)) return;
    const Eigen::Vector3d a = from + t0 * (to - from);
    const Eigen::Vector3d b = from + t1 * (to - from);
    const octomap::point3d pa(float(a.x()), float(a.y()), float(a.z()));
    const octomap::point3d pb(float(b.x()), float(b.y()), float(b.z()));
    if (tree->computeRayKeys(pa, pb, keyray))
      for (const octomap::OcTreeKey& k : keyray)
        if (workspace_keys.contains(k)) emit(k);
    if (t1 < 1.0) {
      octomap::OcTreeKey k;
      if (tree->coordToKeyChecked(pb, k) && workspace_keys.contains(k)) emit(k);
    }
  }

  FrameUpdate compute_update(const DepthFrame& frame, const InsertOptions& o) const {
    const Camera& cam = frame.camera;
    const Eigen::Vector3d origin = cam.X_WC.translation().cast<double>();
    const Eigen::Matrix3d R_WC = cam.X_WC.linear().cast<double>();
    const double max_range = o.max_range;

    // 1. The rays of the sampled pixels.
    std::vector<Ray> rays;
    rays.reserve(std::size_t((frame.height() + o.stride - 1) / o.stride) *
                 std::size_t((frame.width() + o.stride - 1) / o.stride));
    for (int row = 0; row < frame.height(); row += o.stride) {
      for (int col = 0; col < frame.width(); col += o.stride) {
        const float z = frame.at(row, col);
        const Eigen::Vector3d dir_W = R_WC * cam.pixel_ray_C(row, col).cast<double>();
        const bool returned = std::isfinite(z) && z > 0.f;
        if (!returned && !o.no_return_is_free) continue;
        if (returned) {
          const Eigen::Vector3d p_W = origin + double(z) * dir_W;
          const double range = (p_W - origin).norm();
          if (range <= max_range) {
            rays.push_back({p_W, true});
            continue;
          }
        }
        rays.push_back({origin + max_range * dir_W.normalized(), false});
      }
    }

    // 2. Discretisation: one ray per end voxel, to its centre (hits and free ends apart).
    if (o.discretize) {
      std::vector<KeyCode> hit_ends, free_ends;
      for (const Ray& r : rays) {
        octomap::OcTreeKey k;
        const octomap::point3d p(float(r.end_W.x()), float(r.end_W.y()), float(r.end_W.z()));
        if (!tree->coordToKeyChecked(p, k)) continue;  // beyond the tree: dropped
        (r.hit ? hit_ends : free_ends).push_back(pack(k));
      }
      sort_unique(hit_ends);
      sort_unique(free_ends);
      rays.clear();
      for (int pass = 0; pass < 2; ++pass) {
        for (KeyCode c : pass == 0 ? hit_ends : free_ends) {
          const octomap::point3d p = tree->keyToCoord(unpack(c));
          rays.push_back({Eigen::Vector3d(p.x(), p.y(), p.z()), pass == 0});
        }
      }
    }

    // 3. The keys, in parallel over fixed chunks of rays. The result is a set, so neither the
    // chunking nor the thread count changes it.
    const KeyBox grid = ray_key_bounds(origin, rays);
    if (grid.empty()) return {};
    const std::uint64_t dx = std::uint64_t(grid.hi[0] - grid.lo[0] + 1);
    const std::uint64_t dy = std::uint64_t(grid.hi[1] - grid.lo[1] + 1);
    const std::uint64_t dz = std::uint64_t(grid.hi[2] - grid.lo[2] + 1);
    constexpr std::size_t kChunk = 256;
    const std::size_t chunks = (rays.size() + kChunk - 1) / kChunk;
    auto for_each_ray_key = [&](auto&& on_free, auto&& on_hit) {
      tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
        octomap::KeyRay keyray;
        const std::size_t end = std::min(rays.size(), (c + 1) * kChunk);
        for (std::size_t i = c * kChunk; i < end; ++i) {
          const Ray& r = rays[i];
          add_free_keys(origin, r.end_W, keyray,
                        [&](const octomap::OcTreeKey& k) { on_free(c, k); });
          if (r.hit) {
            octomap::OcTreeKey k;
            const octomap::point3d p(float(r.end_W.x()), float(r.end_W.y()), float(r.end_W.z()));
            if (tree->coordToKeyChecked(p, k) && workspace_keys.contains(k)) on_hit(c, k);
          }
        }
      });
    };

    FrameUpdate update;
    // Dense bit sets over the frame's key box dedupe the many keys that neighbouring rays share
    // far faster than sorting them (the box is 300^3 voxels at most for 3 m at 2 cm); their
    // word order is the (z, y, x) key order. A box too large for that falls back to sorting.
    constexpr std::uint64_t kMaxGridBits = std::uint64_t{1} << 28;
    if (dx * dy * dz <= kMaxGridBits) {
      const std::size_t words = std::size_t((dx * dy * dz + 63) / 64);
      std::vector<std::atomic<std::uint64_t>> free_bits(words), hit_bits(words);
      auto bit = [&](const octomap::OcTreeKey& k) {
        return ((std::uint64_t(k[2] - grid.lo[2]) * dy) + std::uint64_t(k[1] - grid.lo[1])) * dx +
               std::uint64_t(k[0] - grid.lo[0]);
      };
      auto set = [&](std::vector<std::atomic<std::uint64_t>>& bits, const octomap::OcTreeKey& k) {
        if (!grid.contains(k)) return;  // cannot happen (see ray_key_bounds); memory safety
        const std::uint64_t b = bit(k);
        const std::uint64_t mask = std::uint64_t{1} << (b & 63);
        std::atomic<std::uint64_t>& w = bits[std::size_t(b >> 6)];
        if ((w.load(std::memory_order_relaxed) & mask) == 0)
          w.fetch_or(mask, std::memory_order_relaxed);
      };
      for_each_ray_key([&](std::size_t, const octomap::OcTreeKey& k) { set(free_bits, k); },
                       [&](std::size_t, const octomap::OcTreeKey& k) { set(hit_bits, k); });
      auto code_of = [&](std::uint64_t b) {
        const std::uint64_t x = b % dx, y = (b / dx) % dy, z = b / (dx * dy);
        return (KeyCode(z + std::uint64_t(grid.lo[2])) << 32) |
               (KeyCode(y + std::uint64_t(grid.lo[1])) << 16) |
               KeyCode(x + std::uint64_t(grid.lo[0]));
      };
      for (std::size_t w = 0; w < words; ++w) {
        const std::uint64_t hits = hit_bits[w].load(std::memory_order_relaxed);
        std::uint64_t frees = free_bits[w].load(std::memory_order_relaxed) & ~hits;  // hits win
        for (std::uint64_t h = hits; h != 0; h &= h - 1)
          update.occupied.push_back(
              code_of(64 * std::uint64_t(w) + std::uint64_t(std::countr_zero(h))));
        for (; frees != 0; frees &= frees - 1)
          update.free.push_back(
              code_of(64 * std::uint64_t(w) + std::uint64_t(std::countr_zero(frees))));
      }
      return update;
    }

    std::vector<FrameUpdate> parts(chunks);
    for_each_ray_key(
        [&](std::size_t c, const octomap::OcTreeKey& k) { parts[c].free.push_back(pack(k)); },
        [&](std::size_t c, const octomap::OcTreeKey& k) { parts[c].occupied.push_back(pack(k)); });
    for (FrameUpdate& p : parts) {
      sort_unique(p.free);
      sort_unique(p.occupied);
      update.free.insert(update.free.end(), p.free.begin(), p.free.end());
      update.occupied.insert(update.occupied.end(), p.occupied.begin(), p.occupied.end());
    }
    sort_unique(update.free);
    sort_unique(update.occupied);
    // Hits win over misses within a frame.
    std::vector<KeyCode> free_only;
    free_only.reserve(update.free.size());
    std::set_difference(update.free.begin(), update.free.end(), update.occupied.begin(),
                        update.occupied.end(), std::back_inserter(free_only));
    update.free = std::move(free_only);
    return update;
  }

  // The key box holding every key the rays from `origin` can touch, within the workspace.
  KeyBox ray_key_bounds(const Eigen::Vector3d& origin, const std::vector<Ray>& rays) const {
    KeyBox kb;
    kb.lo = {kKeyMax + 1, kKeyMax + 1, kKeyMax + 1};
    kb.hi = {-1, -1, -1};
    if (rays.empty()) return kb;
    const double inv = 1.0 / res();
    auto grow = [&](const Eigen::Vector3d& p) {
      for (int a = 0; a < 3; ++a) {
        const double c = std::clamp(p[a], clip_lo[a], clip_hi[a]);
        const int k = int(std::clamp(std::floor(c * inv) + kKeyOffset, 0.0, double(kKeyMax)));
        kb.lo[a] = std::min(kb.lo[a], k);
        kb.hi[a] = std::max(kb.hi[a], k);
      }
    };
    grow(origin);
    for (const Ray& r : rays) grow(r.end_W);
    for (int a = 0; a < 3; ++a) {
      // One voxel of slack for rounding in OctoMap's ray walk; the workspace bounds it.
      kb.lo[a] = std::max(workspace_keys.lo[a], kb.lo[a] - 1);
      kb.hi[a] = std::min(workspace_keys.hi[a], kb.hi[a] + 1);
    }
    return kb;
  }

  void apply(const FrameUpdate& u) {
    // Lazy: inner nodes are brought up to date once, by finish().
    for (KeyCode c : u.free) tree->updateNode(unpack(c), false, true);
    for (KeyCode c : u.occupied) tree->updateNode(unpack(c), true, true);
  }

  void finish() {
    tree->updateInnerOccupancy();
    tree->prune();
  }
};

OccupancyMap::OccupancyMap(const OccupancyMapOptions& options)
    : impl_(std::make_unique<Impl>(options)) {}
OccupancyMap::~OccupancyMap() = default;
OccupancyMap::OccupancyMap(OccupancyMap&&) noexcept = default;
OccupancyMap& OccupancyMap::operator=(OccupancyMap&&) noexcept = default;

OccupancyMap::OccupancyMap(const OccupancyMap& other)
    : impl_(std::make_unique<Impl>(other.impl_->options)) {
  impl_->tree = std::make_unique<octomap::OcTree>(*other.impl_->tree);
}

OccupancyMap& OccupancyMap::operator=(const OccupancyMap& other) {
  if (this != &other) *this = OccupancyMap(other);
  return *this;
}

float OccupancyMap::resolution() const {
  return impl_->options.resolution;
}
const std::optional<WorldBox>& OccupancyMap::workspace() const {
  return impl_->options.workspace_W;
}

void OccupancyMap::insert(const DepthFrame& frame, const InsertOptions& options) {
  insert(std::span<const DepthFrame>(&frame, 1), options);
}

void OccupancyMap::insert(std::span<const DepthFrame> frames, const InsertOptions& options) {
  check_insert_options(options);
  for (std::size_t i = 0; i < frames.size(); ++i) check_frame(frames[i], i);
  if (frames.empty()) return;
  // Rays of all frames at once would hold every frame's key sets in memory; batches of 8 keep
  // the cores busy and the memory bounded.
  constexpr std::size_t kBatch = 8;
  for (std::size_t first = 0; first < frames.size(); first += kBatch) {
    const std::size_t n = std::min(kBatch, frames.size() - first);
    std::vector<FrameUpdate> updates(n);
    tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) {
      updates[i] = impl_->compute_update(frames[first + i], options);
    });
    for (const FrameUpdate& u : updates) impl_->apply(u);  // in frame order
  }
  impl_->finish();
}

VoxelState OccupancyMap::state(const Eigen::Vector3f& p_W) const {
  octomap::OcTreeKey k;
  if (!p_W.allFinite() ||
      !impl_->tree->coordToKeyChecked(octomap::point3d(p_W.x(), p_W.y(), p_W.z()), k))
    return VoxelState::unknown;
  if (!impl_->workspace_keys.contains(k)) return VoxelState::unknown;
  const octomap::OcTreeNode* node = impl_->tree->search(k);
  if (node == nullptr) return VoxelState::unknown;
  return impl_->tree->isNodeOccupied(node) ? VoxelState::occupied : VoxelState::free;
}

OccupancyCounts OccupancyMap::counts() const {
  OccupancyCounts c;
  const octomap::OcTree& tree = *impl_->tree;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const std::uint64_t voxels = std::uint64_t{1} << (3 * (kTreeDepth - int(it.getDepth())));
    if (tree.isNodeOccupied(*it)) {
      c.occupied += voxels;
      ++c.occupied_leaves;
    } else {
      c.free += voxels;
      ++c.free_leaves;
    }
  }
  return c;
}

std::size_t OccupancyMap::clear_near(const SurfelCloud& cloud, float distance) {
  const double res = impl_->res();
  const double d = distance < 0.f ? 2.0 * res : double(distance);
  if (!std::isfinite(d))
    throw InvalidInput("clear_near: distance " + std::to_string(distance) + ", expected finite");
  if (cloud.positions.size() != 3 * cloud.size())
    throw InvalidInput("clear_near: cloud has " + std::to_string(cloud.positions.size()) +
                       " position values for " + std::to_string(cloud.size()) +
                       " surfels, expected 3 per surfel");
  const std::size_t n = cloud.size();
  for (std::size_t i = 0; i < n; ++i)
    if (!cloud.position(i).allFinite())
      throw InvalidInput("clear_near: surfel " + std::to_string(i) + ": position not finite");
  if (n == 0 || d <= 0.0) return 0;

  const KeyBox& ws = impl_->workspace_keys;
  const double d2 = d * d;
  constexpr std::size_t kChunk = 1024;
  const std::size_t chunks = (n + kChunk - 1) / kChunk;
  std::vector<std::vector<KeyCode>> parts(chunks);
  tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
    std::vector<KeyCode>& out = parts[c];
    const std::size_t end = std::min(n, (c + 1) * kChunk);
    for (std::size_t i = c * kChunk; i < end; ++i) {
      const Eigen::Vector3d p = cloud.position(i).cast<double>();
      // Grid indices i whose centre (i + 0.5)·res may lie within d of p.
      std::array<int, 3> lo, hi;
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::max(ws.lo[a], int(std::ceil((p[a] - d) / res - 0.5)) + kKeyOffset);
        hi[a] = std::min(ws.hi[a], int(std::floor((p[a] + d) / res - 0.5)) + kKeyOffset);
      }
      for (int z = lo[2]; z <= hi[2]; ++z) {
        const double dz = (z - kKeyOffset + 0.5) * res - p.z();
        for (int y = lo[1]; y <= hi[1]; ++y) {
          const double dy = (y - kKeyOffset + 0.5) * res - p.y();
          for (int x = lo[0]; x <= hi[0]; ++x) {
            const double dx = (x - kKeyOffset + 0.5) * res - p.x();
            if (dx * dx + dy * dy + dz * dz < d2)
              out.push_back((KeyCode(z) << 32) | (KeyCode(y) << 16) | KeyCode(x));
          }
        }
      }
    }
    sort_unique(out);
  });
  std::vector<KeyCode> keys;
  for (const auto& p : parts) keys.insert(keys.end(), p.begin(), p.end());
  sort_unique(keys);
  octomap::OcTree& tree = *impl_->tree;
  for (KeyCode c : keys) tree.setNodeValue(unpack(c), tree.getClampingThresMinLog(), true);
  impl_->finish();
  return keys.size();
}

VoxelCentres OccupancyMap::voxel_centres(VoxelState state, const WorldBox& box) const {
  check_box(box, "voxel_centres: box");
  const double res = impl_->res();
  const KeyBox kb = keys_of_centres_in(box, res);
  VoxelCentres out;
  out.voxel_size = float(res);
  if (kb.empty()) return out;
  const double count = double(kb.hi[0] - kb.lo[0] + 1) * double(kb.hi[1] - kb.lo[1] + 1) *
                       double(kb.hi[2] - kb.lo[2] + 1);
  if (count > 64e6)
    throw InvalidInput("voxel_centres: box holds " + std::to_string(count) +
                       " voxels, expected at most 64 million");
  const octomap::OcTree& tree = *impl_->tree;
  const KeyBox& ws = impl_->workspace_keys;
  for (int z = kb.lo[2]; z <= kb.hi[2]; ++z) {
    for (int y = kb.lo[1]; y <= kb.hi[1]; ++y) {
      for (int x = kb.lo[0]; x <= kb.hi[0]; ++x) {
        const octomap::OcTreeKey k{octomap::key_type(x), octomap::key_type(y),
                                   octomap::key_type(z)};
        VoxelState s = VoxelState::unknown;
        if (ws.contains(k)) {
          const octomap::OcTreeNode* node = tree.search(k);
          if (node != nullptr)
            s = tree.isNodeOccupied(node) ? VoxelState::occupied : VoxelState::free;
        }
        if (s == state)
          out.centres_W.emplace_back(float((x - kKeyOffset + 0.5) * res),
                                     float((y - kKeyOffset + 0.5) * res),
                                     float((z - kKeyOffset + 0.5) * res));
      }
    }
  }
  return out;
}

void OccupancyMap::write_bt(const std::filesystem::path& path) const {
  write_atomically(path, [&](std::ostream& out) {
    // Debian's OctoMap prints " done." to stderr here (its debug output, not ours).
    if (!impl_->tree->writeBinaryConst(out))
      throw Error(path.string() + ": OctoMap could not write the tree");
  });
}

namespace {

// Walks the binary tree data the way OctoMap's readBinaryNode reads it, but with bounds and
// depth checks, so that a truncated or corrupt file is refused before OctoMap (which checks
// neither) reads it. Returns the number of nodes below and including this one.
std::uint64_t check_bt_node(std::string_view data, std::size_t& pos, int depth,
                            const std::string& file) {
  if (pos + 2 > data.size())
    throw ParseError(file, 0,
                     "tree data truncated at byte " + std::to_string(pos) + " of the data block");
  const auto lo = std::uint8_t(data[pos]), hi = std::uint8_t(data[pos + 1]);
  pos += 2;
  std::uint64_t nodes = 1;
  for (int i = 0; i < 8; ++i) {
    const std::uint8_t bits = i < 4 ? lo : hi;
    const int j = i % 4;
    const bool b0 = (bits >> (2 * j)) & 1, b1 = (bits >> (2 * j + 1)) & 1;
    if (b0 || b1) ++nodes;
  }
  for (int i = 0; i < 8; ++i) {
    const std::uint8_t bits = i < 4 ? lo : hi;
    const int j = i % 4;
    const bool b0 = (bits >> (2 * j)) & 1, b1 = (bits >> (2 * j + 1)) & 1;
    if (b0 && b1) {
      if (depth + 1 >= kTreeDepth)
        throw ParseError(file, 0,
                         "tree data: a node at depth " + std::to_string(depth + 1) +
                             " has children, expected leaves at depth " +
                             std::to_string(kTreeDepth));
      nodes += check_bt_node(data, pos, depth + 1, file) - 1;
    }
  }
  return nodes;
}

}  // namespace

OccupancyMap OccupancyMap::read_bt(const std::filesystem::path& path,
                                   std::optional<WorldBox> workspace_W) {
  const std::string file = path.string();
  const std::string bytes = read_file_bytes(path);
  LineCursor cursor(bytes, file);
  std::string_view line;
  static constexpr std::string_view kHeader = "# Octomap OcTree binary file";
  if (!cursor.next(line) || line.substr(0, kHeader.size()) != kHeader)
    cursor.fail("not an OctoMap .bt file: expected the first line '" + std::string(kHeader) + "'");
  std::string id;
  double res = 0.0;
  std::uint64_t size = 0;
  bool have_res = false, have_size = false, have_data = false;
  while (cursor.next(line)) {
    Tokens tokens(line);
    std::string_view key, value;
    if (!tokens.next(key) || key[0] == '#') continue;
    if (key == "data") {
      have_data = true;
      break;
    }
    if (!tokens.next(value)) cursor.fail(std::string(key) + ": expected a value");
    if (key == "id") {
      id = std::string(value);
    } else if (key == "res") {
      if (!parse_number(value, res) || !std::isfinite(res) || res <= 0.0)
        cursor.fail("res: " + quote_token(value) + ", expected a finite number > 0");
      have_res = true;
    } else if (key == "size") {
      if (!parse_number(value, size))
        cursor.fail("size: " + quote_token(value) + ", expected a node count");
      have_size = true;
    }
    // Other keywords are skipped, as OctoMap does.
  }
  if (!have_data) cursor.fail("header ends without a 'data' line");
  if (id != "OcTree") cursor.fail("id '" + id + "', expected 'OcTree'");
  if (!have_res) cursor.fail("header has no 'res' line");
  if (!have_size) cursor.fail("header has no 'size' line");

  const std::string_view data = std::string_view(bytes).substr(cursor.offset());
  if (size > 0) {
    std::size_t pos = 0;
    const std::uint64_t nodes = check_bt_node(data, pos, 0, file);
    if (nodes != size)
      throw ParseError(file, 0,
                       "tree data holds " + std::to_string(nodes) + " nodes, header says size " +
                           std::to_string(size));
  }

  OccupancyMapOptions options;
  options.resolution = float(res);
  options.workspace_W = workspace_W;
  OccupancyMap map(options);
  octomap::OcTree& tree = *map.impl_->tree;
  if (size > 0) {
    std::istringstream in(std::string(data), std::ios::binary);
    tree.readBinaryData(in);
    if (tree.size() != size)
      throw ParseError(file, 0,
                       "OctoMap read " + std::to_string(tree.size()) + " nodes, expected " +
                           std::to_string(size));
  }
  return map;
}

}  // namespace partgrasp
