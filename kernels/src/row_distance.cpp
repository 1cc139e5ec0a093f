#include "partgrasp/kernels/row_distance.hpp"

#include <algorithm>
#include <array>
#include <cstdlib>
#include <stdexcept>
#include <vector>

namespace partgrasp {

int directed_hausdorff(std::span<const Run> p, std::span<const Run> q, int empty_value) {
  if (p.empty()) return 0;
  if (q.empty()) return empty_value;
  // spec §2.2 "Exact O(runs) sweep": x ↦ dist(x, Q) is 0 on Q, monotone outside its extent and a
  // tent in each gap g (between q[g] and q[g+1]) peaking at μ_g = floor((e_g + s_{g+1}) / 2).
  // So over a P interval [a, b] the maximum sits at a, at b or at a tent top inside [a, b].
  const int n = int(q.size());
  // dist(x) with j the first Q interval whose end is >= x (j may be n).
  auto dist = [&](int x, int j) {
    int best = INT32_MAX;
    if (j < n) best = x >= q[j].first ? 0 : q[j].first - x;
    if (j > 0) best = std::min(best, x - q[j - 1].last);
    return best;
  };
  auto tent_top = [&](int g) { return (q[g].last + q[g + 1].first) >> 1; };  // floor for ≥ -1
  int result = 0, j = 0, g = 0;
  for (const Run& r : p) {
    const int a = r.first, b = r.last;
    while (j < n && q[j].last < a) ++j;
    result = std::max(result, dist(a, j));
    while (j < n && q[j].last < b) ++j;
    result = std::max(result, dist(b, j));
    while (g < n - 1 && tent_top(g) < a) ++g;
    while (g < n - 1 && tent_top(g) <= b) {
      result = std::max(result, tent_top(g) - q[g].last);
      ++g;
    }
  }
  return result;
}

int bish_row_distance(std::span<const Run> x, std::span<const Run> x_holes, std::span<const Run> y,
                      std::span<const Run> y_holes, int length) {
  const int empty = empty_line_distance(length);
  if (x.empty() || y.empty()) return x.empty() && y.empty() ? 0 : empty;
  // spec §2.2: the four directed terms combined by max (ref: HausdorffDist computeDist).
  int d = directed_hausdorff(x, y, empty);
  d = std::max(d, directed_hausdorff(y, x, empty));
  d = std::max(d, directed_hausdorff(x_holes, y_holes, empty));
  return std::max(d, directed_hausdorff(y_holes, x_holes, empty));
}

int bish_row_distance(std::span<const Run> x, std::span<const Run> y, int length) {
  // Image lines have a few runs: build the hole classes on the stack, on the heap if long.
  constexpr std::size_t kStackRuns = 256;
  if (x.size() < kStackRuns && y.size() < kStackRuns) {
    std::array<Run, kStackRuns> hx, hy;
    const std::size_t nx = hole_class(x, hx), ny = hole_class(y, hy);
    return bish_row_distance(x, std::span<const Run>(hx.data(), nx), y,
                             std::span<const Run>(hy.data(), ny), length);
  }
  std::vector<Run> hx(x.size() + 1), hy(y.size() + 1);
  const std::size_t nx = hole_class(x, hx), ny = hole_class(y, hy);
  return bish_row_distance(x, std::span<const Run>(hx.data(), nx), y,
                           std::span<const Run>(hy.data(), ny), length);
}

int row_distance_lower_bound(std::span<const Run> x, std::span<const Run> y, int length) {
  if (x.empty() || y.empty()) return x.empty() && y.empty() ? 0 : empty_line_distance(length);
  // spec §8.2 Lemma 1.
  return std::max(std::abs(x.front().first - y.front().first),
                  std::abs(x.back().last - y.back().last));
}

}  // namespace partgrasp
