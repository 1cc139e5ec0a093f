// Surfel fusion with known poses (see the header for the algorithm and its sources).
#include "partgrasp/pipeline/perception/surfel_fusion.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "partgrasp/engine/error.hpp"

namespace partgrasp {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// Up to this many distinct (object, part) pairs are counted exactly per surfel; beyond it the
// least counted one is replaced (the space-saving heavy-hitter sketch), which still finds the
// most frequent pair whenever it holds more than a quarter of the votes.
constexpr int kVoteSlots = 4;

struct Vote {
  std::int32_t object = -1, part = -1, count = 0;
};
using VoteTable = std::array<Vote, kVoteSlots>;

void cast_vote(VoteTable& table, std::int32_t object, std::int32_t part) {
  int least = 0;
  for (int k = 0; k < kVoteSlots; ++k) {
    Vote& v = table[k];
    if (v.count > 0 && v.object == object && v.part == part) {
      ++v.count;
      return;
    }
    if (v.count == 0) {  // slots fill in order, so the pair is new
      v = {object, part, 1};
      return;
    }
    if (v.count < table[least].count) least = k;
  }
  table[least] = {object, part, table[least].count + 1};
}

// The winning pair: highest count, ties to the earlier slot (the pair seen first).
const Vote* winner(const VoteTable& table) {
  const Vote* best = nullptr;
  for (const Vote& v : table)
    if (v.count > 0 && (best == nullptr || v.count > best->count)) best = &v;
  return best;
}

std::string frame_name(std::size_t f) {
  return "frame " + std::to_string(f);
}

bool finite(float x) {
  return std::isfinite(x);
}

void validate_frame(const DepthFrame& frame, std::size_t f) {
  const Intrinsics& K = frame.camera.K;
  if (K.width <= 0 || K.height <= 0)
    throw InvalidInput(frame_name(f) + ": image size " + std::to_string(K.width) + " x " +
                       std::to_string(K.height) + ", expected positive");
  if (!(finite(K.fx) && K.fx > 0.f && finite(K.fy) && K.fy > 0.f))
    throw InvalidInput(frame_name(f) + ": focal length fx " + std::to_string(K.fx) + ", fy " +
                       std::to_string(K.fy) + ", expected finite and > 0");
  if (!(finite(K.cx) && finite(K.cy)))
    throw InvalidInput(frame_name(f) + ": principal point is not finite");
  const Eigen::Matrix4f& X = frame.camera.X_WC.matrix();
  if (!X.allFinite())
    throw InvalidInput(frame_name(f) + ": pose X_WC is not finite, expected a rigid transform");
  const Eigen::Matrix3f R = frame.camera.X_WC.linear();
  if (!(R.transpose() * R).isIdentity(1e-3f) || R.determinant() < 0.f)
    throw InvalidInput(frame_name(f) + ": pose X_WC's linear part is not a rotation");
  const std::size_t pixels = frame.pixels();
  if (frame.depth.size() != pixels)
    throw InvalidInput(frame_name(f) + ": depth has " + std::to_string(frame.depth.size()) +
                       " values, expected width x height = " + std::to_string(pixels));
  if (!frame.object.empty() && frame.object.size() != pixels)
    throw InvalidInput(frame_name(f) + ": object ids have " + std::to_string(frame.object.size()) +
                       " values, expected 0 or width x height = " + std::to_string(pixels));
  if (!frame.part.empty() && frame.part.size() != pixels)
    throw InvalidInput(frame_name(f) + ": part ids have " + std::to_string(frame.part.size()) +
                       " values, expected 0 or width x height = " + std::to_string(pixels));
}

// The measurements of one frame on its sample grid, cell (i, j) = pixel (i s, j s).
struct Measurements {
  int grid_w = 0, grid_h = 0;
  std::vector<std::uint8_t> valid;          // sample has a depth in range
  std::vector<Eigen::Vector3f> v_C;         // back-projected point
  std::vector<float> z;                     // its depth (kInf where invalid)
  std::vector<Eigen::Vector3f> dh_C, dv_C;  // point differences along the grid (zero: none)
  std::vector<std::int32_t> rough;          // 1: invalid or next to a hole or depth jump
  // Window sums of dh_C, dv_C and rough (after the row pass, then after the column pass).
  std::vector<Eigen::Vector3f> sum_h_C, sum_v_C, row_h_C, row_v_C;
  std::vector<std::int32_t> sum_rough, row_rough;
  std::vector<std::uint8_t> usable;  // valid, with a normal, not grazing
  std::vector<Eigen::Vector3f> p_W, n_W;
  std::vector<float> radius, weight;
};

class Fuser {
 public:
  explicit Fuser(const FusionOptions& o)
      : o_(o),
        cos_normal_(std::cos(o.max_normal_angle_deg * std::numbers::pi_v<float> / 180.f)),
        cos_view_(std::cos(o.max_view_angle_deg * std::numbers::pi_v<float> / 180.f)) {}

  void add_frame(const DepthFrame& frame) {
    compute_measurements(frame);
    build_index_map(frame.camera);
    associate();
    apply(frame);
  }

  SurfelMap finish(bool with_truth) const;

 private:
  void compute_measurements(const DepthFrame& frame);
  void build_index_map(const Camera& camera);
  void associate();
  void apply(const DepthFrame& frame);

  float depth_tolerance(float z) const {
    return std::max(o_.depth_threshold_min, o_.depth_threshold_per_m2 * z * z);
  }

  const FusionOptions& o_;
  const float cos_normal_, cos_view_;

  // The map so far.
  std::vector<Eigen::Vector3f> p_W_, n_W_;
  std::vector<float> radius_, confidence_;
  std::vector<std::int32_t> observations_;
  std::vector<VoteTable> votes_;  // one per surfel once a frame had truth, else empty
  bool any_truth_ = false;

  // Per-frame scratch, reused.
  Measurements m_;
  std::vector<std::int32_t> cell_of_surfel_;
  std::vector<float> z_of_surfel_;
  // Per grid cell of the index map: the nearest surfel centre (id -1: none), with a copy of what
  // association reads, so the search touches one small block instead of the whole map.
  struct IndexCell {
    Eigen::Vector3f p_W;
    float z;
    Eigen::Vector3f n_W;
    float r2;
    std::int32_t id;
  };
  std::vector<IndexCell> index_;
  std::vector<std::int32_t> chosen_;  // per measurement: its surfel, or -1
  std::vector<float> chosen_d2_;
  std::vector<std::int32_t> claim_;  // per surfel: the measurement that updates it, or -1
  std::vector<float> claim_d2_;
  std::vector<std::int32_t> claimed_;  // surfels with a claim this frame, in claim order
};

void Fuser::compute_measurements(const DepthFrame& frame) {
  const Intrinsics& K = frame.camera.K;
  const int s = o_.pixel_stride;
  Measurements& m = m_;
  m.grid_w = (K.width + s - 1) / s;
  m.grid_h = (K.height + s - 1) / s;
  const int gw = m.grid_w, gh = m.grid_h;
  const std::size_t cells = std::size_t(gw) * gh;
  m.valid.assign(cells, 0);
  m.v_C.resize(cells);
  m.z.assign(cells, kInf);
  m.dh_C.resize(cells);
  m.dv_C.resize(cells);
  m.rough.resize(cells);
  for (auto* v : {&m.sum_h_C, &m.sum_v_C, &m.row_h_C, &m.row_v_C}) v->resize(cells);
  m.sum_rough.resize(cells);
  m.row_rough.resize(cells);
  m.usable.assign(cells, 0);
  m.p_W.resize(cells);
  m.n_W.resize(cells);
  m.radius.resize(cells);
  m.weight.resize(cells);

  // Pass 1: back-projection. NaN and ±inf fail the range test, so they read as no return.
  tbb::parallel_for(tbb::blocked_range<int>(0, gh), [&](const tbb::blocked_range<int>& rows) {
    for (int i = rows.begin(); i < rows.end(); ++i)
      for (int j = 0; j < gw; ++j) {
        const std::size_t c = std::size_t(i) * gw + j;
        const float z = frame.at(i * s, j * s);
        if (!(z >= o_.min_depth && z <= o_.max_depth)) continue;
        m.valid[c] = 1;
        m.z[c] = z;
        m.v_C[c] = z * frame.camera.pixel_ray_C(i * s, j * s);
      }
  });

  // A neighbour `steps` samples away lies on the same surface unless its depth jumps.
  auto continuous = [&](std::size_t a, std::size_t b, int steps) {
    return m.valid[b] && std::abs(m.z[a] - m.z[b]) <= o_.depth_jump_per_m * m.z[a] * steps;
  };
  // Pass 2: central differences of points along rows and columns (one-sided at edges and jumps,
  // doubled so both kinds have the same baseline).
  tbb::parallel_for(tbb::blocked_range<int>(0, gh), [&](const tbb::blocked_range<int>& rows) {
    for (int i = rows.begin(); i < rows.end(); ++i)
      for (int j = 0; j < gw; ++j) {
        const std::size_t c = std::size_t(i) * gw + j;
        m.dh_C[c].setZero();
        m.dv_C[c].setZero();
        m.rough[c] = 1;
        if (!m.valid[c]) continue;
        bool smooth = true;
        auto difference = [&](bool has_prev, std::size_t prev, bool has_next, std::size_t next) {
          const bool a = has_prev && continuous(c, prev, 1);
          const bool b = has_next && continuous(c, next, 1);
          // The image border is no hole: windows are clipped there alike in both paths below.
          smooth = smooth && (a || !has_prev) && (b || !has_next);
          if (a && b) return Eigen::Vector3f(m.v_C[next] - m.v_C[prev]);
          if (b) return Eigen::Vector3f(2.f * (m.v_C[next] - m.v_C[c]));
          if (a) return Eigen::Vector3f(2.f * (m.v_C[c] - m.v_C[prev]));
          return Eigen::Vector3f(Eigen::Vector3f::Zero());
        };
        m.dh_C[c] = difference(j > 0, c - 1, j + 1 < gw, c + 1);
        m.dv_C[c] = difference(i > 0, c - gw, i + 1 < gh, c + gw);
        m.rough[c] = !smooth;
      }
  });

  // Window sums by a row pass and a column pass (each a plain sum of 2 h + 1 terms, so the
  // result does not depend on how rows are split among threads).
  const int h = o_.normal_window;
  // One pass: out[c] = the sum of in over the 2 h + 1 cells along rows (along_columns = false: j ±
  // h) or along columns (i ± h), clipped at the grid's edge.
  auto window_pass = [&](bool along_columns, const std::vector<Eigen::Vector3f>& in_h,
                         const std::vector<Eigen::Vector3f>& in_v,
                         const std::vector<std::int32_t>& in_rough,
                         std::vector<Eigen::Vector3f>& out_h, std::vector<Eigen::Vector3f>& out_v,
                         std::vector<std::int32_t>& out_rough) {
    tbb::parallel_for(tbb::blocked_range<int>(0, gh), [&](const tbb::blocked_range<int>& rows) {
      for (int i = rows.begin(); i < rows.end(); ++i)
        for (int j = 0; j < gw; ++j) {
          const std::size_t c = std::size_t(i) * gw + j;
          const int at = along_columns ? i : j, size = along_columns ? gh : gw;
          const std::size_t step = along_columns ? std::size_t(gw) : 1;
          Eigen::Vector3f a = Eigen::Vector3f::Zero(), b = Eigen::Vector3f::Zero();
          std::int32_t r = 0;
          for (int k = std::max(0, at - h); k <= std::min(size - 1, at + h); ++k) {
            const std::size_t n = c - std::size_t(at) * step + std::size_t(k) * step;
            a += in_h[n];
            b += in_v[n];
            r += in_rough[n];
          }
          out_h[c] = a;
          out_v[c] = b;
          out_rough[c] = r;
        }
    });
  };
  window_pass(false, m.dh_C, m.dv_C, m.rough, m.row_h_C, m.row_v_C, m.row_rough);
  window_pass(true, m.row_h_C, m.row_v_C, m.row_rough, m.sum_h_C, m.sum_v_C, m.sum_rough);

  // Pass 3: normals from the window sums of the differences, weights, radii, world frame.
  const Eigen::Matrix3f R_WC = frame.camera.X_WC.linear();
  const Eigen::Vector3f t_WC = frame.camera.X_WC.translation();
  const float half_diagonal = 0.5f * std::hypot(float(K.width), float(K.height));
  const float f = 0.5f * (K.fx + K.fy);
  const float inv_two_sigma2 = 1.f / (2.f * o_.confidence_sigma * o_.confidence_sigma);
  tbb::parallel_for(tbb::blocked_range<int>(0, gh), [&](const tbb::blocked_range<int>& rows) {
    for (int i = rows.begin(); i < rows.end(); ++i)
      for (int j = 0; j < gw; ++j) {
        const std::size_t c = std::size_t(i) * gw + j;
        if (!m.valid[c]) continue;
        Eigen::Vector3f sh = m.sum_h_C[c], sv = m.sum_v_C[c];
        // A window with a hole or a depth jump: only the samples continuous with this one.
        if (m.sum_rough[c] != 0) sh.setZero(), sv.setZero();
        for (int di = -h; di <= h && m.sum_rough[c] != 0; ++di) {
          const int ii = i + di;
          if (ii < 0 || ii >= gh) continue;
          for (int dj = -h; dj <= h; ++dj) {
            const int jj = j + dj;
            if (jj < 0 || jj >= gw) continue;
            const std::size_t n = std::size_t(ii) * gw + jj;
            if (n != c && !continuous(c, n, std::max(std::abs(di), std::abs(dj)))) continue;
            sh += m.dh_C[n];
            sv += m.dv_C[n];
          }
        }
        // Grid x (right) × grid y (down) points away from the sensor; flipped below if needed.
        Eigen::Vector3f n_C = sh.cross(sv);
        const float len = n_C.norm();
        if (!(len > 0.f) || !std::isfinite(len)) continue;
        n_C /= len;
        const Eigen::Vector3f ray = m.v_C[c].normalized();
        float cos_view = n_C.dot(ray);
        if (cos_view > 0.f) {
          n_C = -n_C;
          cos_view = -cos_view;
        }
        cos_view = -cos_view;
        if (cos_view < cos_view_) continue;
        const int row = i * s, col = j * s;
        const float gamma = std::hypot(col + 0.5f - K.cx, row + 0.5f - K.cy) / half_diagonal;
        m.weight[c] = std::exp(-gamma * gamma * inv_two_sigma2);
        // ElasticFusion's |n_z| (exact for the footprint on a plane facing the sensor); the
        // grazing test above already bounds it away from 0 near the image centre, max_radius
        // elsewhere.
        m.radius[c] = std::min(
            std::numbers::sqrt2_v<float> * s * m.z[c] / (f * std::max(std::abs(n_C.z()), 1e-3f)),
            o_.max_radius);
        m.p_W[c] = R_WC * m.v_C[c] + t_WC;
        m.n_W[c] = R_WC * n_C;
        m.usable[c] = 1;
      }
  });
}

void Fuser::build_index_map(const Camera& camera) {
  const std::size_t n = p_W_.size();
  const int s = o_.pixel_stride;
  const int gw = m_.grid_w, gh = m_.grid_h;
  const Eigen::Matrix3f R_CW = camera.X_WC.linear().transpose();
  const Eigen::Vector3f t_CW = -(R_CW * camera.X_WC.translation());
  const Eigen::Vector3f eye_W = camera.X_WC.translation();
  const Intrinsics& K = camera.K;
  cell_of_surfel_.resize(n);
  z_of_surfel_.resize(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t k = r.begin(); k < r.end(); ++k) {
                        cell_of_surfel_[k] = -1;
                        // Back faces cannot be the visible surface.
                        if (n_W_[k].dot(eye_W - p_W_[k]) <= 0.f) continue;
                        const Eigen::Vector3f p_C = R_CW * p_W_[k] + t_CW;
                        if (!(p_C.z() > 0.f)) continue;
                        const float u = K.fx * p_C.x() / p_C.z() + K.cx;
                        const float v = K.fy * p_C.y() / p_C.z() + K.cy;
                        // The cell whose sample pixel centre (j s + 0.5) is nearest.
                        const float gj = std::floor((u - 0.5f) / s + 0.5f);
                        const float gi = std::floor((v - 0.5f) / s + 0.5f);
                        if (!(gj >= 0.f && gj < gw && gi >= 0.f && gi < gh)) continue;
                        cell_of_surfel_[k] = int(gi) * gw + int(gj);
                        z_of_surfel_[k] = p_C.z();
                      }
                    });
  // The z-buffer itself is filled in surfel order: the nearest wins, ties to the lower index.
  index_.assign(std::size_t(gw) * gh, IndexCell{{}, kInf, {}, 0.f, -1});
  for (std::size_t k = 0; k < n; ++k) {
    const std::int32_t c = cell_of_surfel_[k];
    if (c >= 0 && z_of_surfel_[k] < index_[c].z) index_[c].z = z_of_surfel_[k], index_[c].id = k;
  }
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, index_.size()),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t c = r.begin(); c < r.end(); ++c) {
                        IndexCell& cell = index_[c];
                        if (cell.id < 0) continue;
                        cell.p_W = p_W_[cell.id];
                        cell.n_W = n_W_[cell.id];
                        cell.r2 = radius_[cell.id] * radius_[cell.id];
                      }
                    });
}

void Fuser::associate() {
  const int gw = m_.grid_w, gh = m_.grid_h;
  const std::size_t cells = std::size_t(gw) * gh;
  const int w = o_.search_cells;
  chosen_.assign(cells, -1);
  chosen_d2_.assign(cells, kInf);
  if (p_W_.empty()) return;
  tbb::parallel_for(tbb::blocked_range<int>(0, gh), [&](const tbb::blocked_range<int>& rows) {
    for (int i = rows.begin(); i < rows.end(); ++i)
      for (int j = 0; j < gw; ++j) {
        const std::size_t c = std::size_t(i) * gw + j;
        if (!m_.usable[c]) continue;
        const float z = m_.z[c];
        const float tolerance = depth_tolerance(z);
        const Eigen::Vector3f& p = m_.p_W[c];
        const Eigen::Vector3f& nm = m_.n_W[c];
        std::int32_t best = -1;
        float best_d2 = kInf;
        for (int ii = std::max(0, i - w); ii <= std::min(gh - 1, i + w); ++ii)
          for (int jj = std::max(0, j - w); jj <= std::min(gw - 1, j + w); ++jj) {
            const IndexCell& cell = index_[std::size_t(ii) * gw + jj];
            // An empty cell has z = inf, so it fails the depth test.
            if (!(std::abs(cell.z - z) <= tolerance) || cell.n_W.dot(nm) < cos_normal_) continue;
            const Eigen::Vector3f d = p - cell.p_W;
            const float along = d.dot(cell.n_W);
            const float d2 = d.squaredNorm() - along * along;  // in the surfel's tangent plane
            if (d2 > cell.r2 || !(d2 < best_d2)) continue;
            best = cell.id;
            best_d2 = d2;
          }
        chosen_[c] = best;
        chosen_d2_[c] = best_d2;
      }
  });
}

void Fuser::apply(const DepthFrame& frame) {
  const int s = o_.pixel_stride;
  const int gw = m_.grid_w;
  const std::size_t cells = chosen_.size();
  const std::size_t n_old = p_W_.size();
  const bool truth = frame.has_truth();
  if (truth && !any_truth_) {
    any_truth_ = true;
    votes_.assign(n_old, VoteTable{});
  }
  auto truth_of = [&](std::size_t c, std::int32_t& object, std::int32_t& part) {
    const std::size_t pixel = std::size_t(c / gw) * s * frame.width() + std::size_t(c % gw) * s;
    object = frame.object[pixel];
    part = frame.part.empty() ? -1 : frame.part[pixel];
  };

  // Each surfel's update: the measurement nearest its centre, ties to the lower pixel index.
  claim_.resize(n_old, -1);
  claim_d2_.resize(n_old, kInf);
  claimed_.clear();
  for (std::size_t c = 0; c < cells; ++c) {
    const std::int32_t k = chosen_[c];
    if (k < 0) continue;
    if (claim_[k] < 0) {
      claimed_.push_back(k);
    } else if (!(chosen_d2_[c] < claim_d2_[k])) {
      continue;
    }
    claim_[k] = std::int32_t(c);
    claim_d2_[k] = chosen_d2_[c];
  }
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, claimed_.size()),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t q = r.begin(); q < r.end(); ++q) {
                        const std::int32_t k = claimed_[q];
                        const std::size_t c = std::size_t(claim_[k]);
                        const float w = m_.weight[c];
                        const float conf = confidence_[k];
                        const float total = conf + w;
                        p_W_[k] = (conf * p_W_[k] + w * m_.p_W[c]) / total;
                        const Eigen::Vector3f n = conf * n_W_[k] + w * m_.n_W[c];
                        // Opposite normals never associate (max 180° is refused by validate),
                        // so n is not zero.
                        n_W_[k] = n.normalized();
                        radius_[k] = std::min(radius_[k], m_.radius[c]);
                        confidence_[k] = total;
                        ++observations_[k];
                        if (truth) {
                          std::int32_t object, part;
                          truth_of(c, object, part);
                          cast_vote(votes_[k], object, part);
                        }
                        claim_[k] = -1;
                        claim_d2_[k] = kInf;
                      }
                    });

  // New surfels, in pixel order.
  for (std::size_t c = 0; c < cells; ++c) {
    if (!m_.usable[c] || chosen_[c] >= 0) continue;
    p_W_.push_back(m_.p_W[c]);
    n_W_.push_back(m_.n_W[c]);
    radius_.push_back(m_.radius[c]);
    confidence_.push_back(m_.weight[c]);
    observations_.push_back(1);
    if (any_truth_) {
      votes_.emplace_back();
      if (truth) {
        std::int32_t object, part;
        truth_of(c, object, part);
        cast_vote(votes_.back(), object, part);
      }
    }
  }
}

SurfelMap Fuser::finish(bool with_truth) const {
  SurfelMap map;
  const std::size_t n = p_W_.size();
  std::size_t kept = 0;
  for (std::size_t k = 0; k < n; ++k)
    kept += confidence_[k] >= o_.c_stable && observations_[k] >= o_.min_observations;
  map.cloud.reserve(kept);
  map.confidence.reserve(kept);
  map.observations.reserve(kept);
  if (with_truth) {
    map.object.reserve(kept);
    map.part.reserve(kept);
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (!(confidence_[k] >= o_.c_stable && observations_[k] >= o_.min_observations)) continue;
    map.cloud.push_back(p_W_[k], n_W_[k], radius_[k]);
    map.confidence.push_back(confidence_[k]);
    map.observations.push_back(observations_[k]);
    if (with_truth) {
      const Vote* v = winner(votes_[k]);
      map.object.push_back(v != nullptr ? v->object : -1);
      map.part.push_back(v != nullptr ? v->part : -1);
    }
  }
  return map;
}

void require(bool ok, const char* field, float value, const char* expected) {
  if (!ok)
    throw InvalidInput(std::string("FusionOptions.") + field + ": " + std::to_string(value) +
                       ", expected " + expected);
}

}  // namespace

void validate(const FusionOptions& o) {
  require(o.pixel_stride >= 1 && o.pixel_stride <= 64, "pixel_stride", float(o.pixel_stride),
          "an integer in [1, 64]");
  require(finite(o.min_depth) && o.min_depth > 0.f, "min_depth", o.min_depth, "finite and > 0");
  require(finite(o.max_depth) && o.max_depth > o.min_depth, "max_depth", o.max_depth,
          "finite and > min_depth");
  require(finite(o.depth_threshold_min) && o.depth_threshold_min >= 0.f, "depth_threshold_min",
          o.depth_threshold_min, "finite and >= 0");
  require(finite(o.depth_threshold_per_m2) && o.depth_threshold_per_m2 >= 0.f,
          "depth_threshold_per_m2", o.depth_threshold_per_m2, "finite and >= 0");
  require(o.max_normal_angle_deg >= 0.f && o.max_normal_angle_deg < 90.f, "max_normal_angle_deg",
          o.max_normal_angle_deg, "in [0, 90)");
  require(o.search_cells >= 0 && o.search_cells <= 8, "search_cells", float(o.search_cells),
          "an integer in [0, 8]");
  require(o.max_view_angle_deg > 0.f && o.max_view_angle_deg < 90.f, "max_view_angle_deg",
          o.max_view_angle_deg, "in (0, 90)");
  require(o.normal_window >= 0 && o.normal_window <= 8, "normal_window", float(o.normal_window),
          "an integer in [0, 8]");
  require(finite(o.depth_jump_per_m) && o.depth_jump_per_m > 0.f, "depth_jump_per_m",
          o.depth_jump_per_m, "finite and > 0");
  require(finite(o.confidence_sigma) && o.confidence_sigma > 0.f, "confidence_sigma",
          o.confidence_sigma, "finite and > 0");
  require(finite(o.max_radius) && o.max_radius > 0.f, "max_radius", o.max_radius, "finite and > 0");
  require(finite(o.c_stable) && o.c_stable >= 0.f, "c_stable", o.c_stable, "finite and >= 0");
  require(o.min_observations >= 0, "min_observations", float(o.min_observations), ">= 0");
}

SurfelMap fuse(std::span<const DepthFrame> frames, const FusionOptions& options) {
  validate(options);
  // All frames are checked before any work, so a bad last frame costs nothing.
  bool with_truth = false;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    validate_frame(frames[f], f);
    with_truth = with_truth || frames[f].has_truth();
  }
  Fuser fuser(options);
  for (const DepthFrame& frame : frames) fuser.add_frame(frame);
  return fuser.finish(with_truth);
}

}  // namespace partgrasp
