#include "partgrasp/pipeline/execution/box_decomposition.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <string>
#include <utility>

#include "partgrasp/engine/error.hpp"

namespace partgrasp {

namespace {

// Cell states.
constexpr std::int8_t kUnknown = 0, kShell = 1, kOutside = 2, kInterior = 3;

struct Grid {
  Eigen::Vector3d origin;  // corner of cell (0, 0, 0)
  double voxel = 0;
  std::array<std::int64_t, 3> n{};

  std::int64_t index(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return (k * n[1] + j) * n[0] + i;
  }
  std::int64_t size() const { return n[0] * n[1] * n[2]; }
};

}  // namespace

std::vector<PartBox> decompose_into_boxes(const TriMesh& mesh,
                                          const BoxDecompositionOptions& options) {
  if (mesh.faces.empty()) throw InvalidInput("decompose_into_boxes: the mesh has no faces");
  if (!(options.voxel > 0) || !std::isfinite(options.voxel))
    throw InvalidInput("decompose_into_boxes: voxel must be finite and > 0");
  validate(mesh, "decompose_into_boxes");

  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (const std::array<std::int32_t, 3>& f : mesh.faces)
    for (std::int32_t v : f) {
      lo = lo.cwiseMin(mesh.vertices[v].cast<double>());
      hi = hi.cwiseMax(mesh.vertices[v].cast<double>());
    }
  // One empty cell of padding on every side, so the outside is connected around the object.
  Grid g;
  g.voxel = options.voxel;
  g.origin = lo - Eigen::Vector3d::Constant(g.voxel);
  for (int a = 0; a < 3; ++a) g.n[a] = std::int64_t(std::floor((hi[a] - lo[a]) / g.voxel)) + 3;
  if (double(g.n[0]) * double(g.n[1]) * double(g.n[2]) > double(options.max_cells))
    throw InvalidInput("decompose_into_boxes: a " + std::to_string(g.n[0]) + " x " +
                       std::to_string(g.n[1]) + " x " + std::to_string(g.n[2]) +
                       " grid is more than max_cells = " + std::to_string(options.max_cells) +
                       " (the voxel is too small for the mesh's size)");

  const auto cell_of = [&](const Eigen::Vector3d& p) {
    std::array<std::int64_t, 3> c{};
    for (int a = 0; a < 3; ++a)
      c[a] = std::clamp<std::int64_t>(std::int64_t(std::floor((p[a] - g.origin[a]) / g.voxel)), 0,
                                      g.n[a] - 1);
    return g.index(c[0], c[1], c[2]);
  };

  // 1. Shell: (cell, label) for every sample; a cell's label is its most frequent one.
  std::vector<std::pair<std::int64_t, std::int32_t>> samples;
  const double step = 0.5 * g.voxel;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Eigen::Vector3d a = mesh.vertices[mesh.faces[f][0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[mesh.faces[f][1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[mesh.faces[f][2]].cast<double>();
    const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    const int m = std::max(1, int(std::ceil(longest / step)));
    const std::int32_t label = mesh.face_labels.empty() ? -1 : mesh.face_labels[f];
    for (int i = 0; i <= m; ++i)
      for (int j = 0; i + j <= m; ++j) {
        const double u = double(i) / m, v = double(j) / m;
        samples.emplace_back(cell_of(a + u * (b - a) + v * (c - a)), label);
      }
  }
  std::sort(samples.begin(), samples.end());
  std::vector<std::int8_t> state(std::size_t(g.size()), kUnknown);
  std::vector<std::int32_t> label(std::size_t(g.size()), -1);
  for (std::size_t s = 0; s < samples.size();) {
    const std::int64_t cell = samples[s].first;
    std::int32_t best = samples[s].second;
    std::size_t best_count = 0;
    while (s < samples.size() && samples[s].first == cell) {
      std::size_t e = s;
      while (e < samples.size() && samples[e] == samples[s]) ++e;
      if (e - s > best_count) best_count = e - s, best = samples[s].second;  // ties: smaller
      s = e;
    }
    state[cell] = kShell;
    label[cell] = best;
  }

  const auto for_neighbours = [&](std::int64_t cell, auto&& visit) {
    const std::int64_t i = cell % g.n[0], j = (cell / g.n[0]) % g.n[1],
                       k = cell / (g.n[0] * g.n[1]);
    if (i > 0) visit(cell - 1);
    if (i + 1 < g.n[0]) visit(cell + 1);
    if (j > 0) visit(cell - g.n[0]);
    if (j + 1 < g.n[1]) visit(cell + g.n[0]);
    if (k > 0) visit(cell - g.n[0] * g.n[1]);
    if (k + 1 < g.n[2]) visit(cell + g.n[0] * g.n[1]);
  };

  // 2. Outside: flood fill from the padded corner through non-shell cells.
  std::deque<std::int64_t> queue{0};
  state[0] = kOutside;
  while (!queue.empty()) {
    const std::int64_t cell = queue.front();
    queue.pop_front();
    for_neighbours(cell, [&](std::int64_t n) {
      if (state[n] == kUnknown) state[n] = kOutside, queue.push_back(n);
    });
  }
  // Interior cells take the label of the nearest shell cell (breadth first, cell order).
  for (std::int64_t cell = 0; cell < g.size(); ++cell)
    if (state[cell] == kShell) queue.push_back(cell);
  while (!queue.empty()) {
    const std::int64_t cell = queue.front();
    queue.pop_front();
    for_neighbours(cell, [&](std::int64_t n) {
      if (state[n] == kUnknown) state[n] = kInterior, label[n] = label[cell], queue.push_back(n);
    });
  }

  // 3. Greedy boxes over the solid cells of one label.
  std::vector<std::uint8_t> used(std::size_t(g.size()), 0);
  const auto free_solid = [&](std::int64_t cell, std::int32_t l) {
    return (state[cell] == kShell || state[cell] == kInterior) && !used[cell] && label[cell] == l;
  };
  std::vector<PartBox> boxes;
  for (std::int64_t k = 0; k < g.n[2]; ++k)
    for (std::int64_t j = 0; j < g.n[1]; ++j)
      for (std::int64_t i = 0; i < g.n[0]; ++i) {
        const std::int64_t start = g.index(i, j, k);
        if (!free_solid(start, label[start])) continue;
        const std::int32_t l = label[start];
        std::int64_t i1 = i + 1;  // exclusive ends
        while (i1 < g.n[0] && free_solid(g.index(i1, j, k), l)) ++i1;
        const auto row_free = [&](std::int64_t jj, std::int64_t kk) {
          for (std::int64_t ii = i; ii < i1; ++ii)
            if (!free_solid(g.index(ii, jj, kk), l)) return false;
          return true;
        };
        std::int64_t j1 = j + 1;
        while (j1 < g.n[1] && row_free(j1, k)) ++j1;
        std::int64_t k1 = k + 1;
        const auto slab_free = [&](std::int64_t kk) {
          for (std::int64_t jj = j; jj < j1; ++jj)
            if (!row_free(jj, kk)) return false;
          return true;
        };
        while (k1 < g.n[2] && slab_free(k1)) ++k1;
        for (std::int64_t kk = k; kk < k1; ++kk)
          for (std::int64_t jj = j; jj < j1; ++jj)
            for (std::int64_t ii = i; ii < i1; ++ii) used[g.index(ii, jj, kk)] = 1;
        PartBox box;
        const Eigen::Vector3d c0 =
            g.origin + g.voxel * Eigen::Vector3d(double(i), double(j), double(k));
        const Eigen::Vector3d c1 =
            g.origin + g.voxel * Eigen::Vector3d(double(i1), double(j1), double(k1));
        box.centre = 0.5 * (c0 + c1);
        box.half_size = 0.5 * (c1 - c0);
        box.label = l;
        boxes.push_back(box);
      }
  return boxes;
}

}  // namespace partgrasp
