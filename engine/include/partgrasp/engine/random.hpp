// A small counter-based random generator whose draws are the same bytes on every platform and
// standard library (std::uniform_real_distribution's algorithm is left open by the standard, so
// it is not used where a seed must reproduce data: sampling, procedural objects, scenes).
#pragma once

#include <cstdint>

namespace partgrasp {

// splitmix64's output function (Steele, Lea, Flood 2014): a bijective 64-bit mixer.
constexpr std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// A splitmix64 stream. Streams for (seed, stream) pairs are independent, so work item i can draw
// from stream i on whichever thread runs it.
class SplitMix64 {
 public:
  static constexpr std::uint64_t kGolden = 0x9E3779B97F4A7C15ull;

  explicit constexpr SplitMix64(std::uint64_t seed, std::uint64_t stream = 0)
      : state_(mix64(seed) ^ mix64(stream + kGolden)) {}

  constexpr std::uint64_t next() {
    state_ += kGolden;
    return mix64(state_);
  }
  // Uniform in [0, 1): the top 53 bits as a double.
  constexpr double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  // Uniform in [lo, hi).
  constexpr double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [0, n) for n > 0 (multiply-shift; the bias is below 2^-32 for n < 2^32).
  constexpr std::uint32_t below(std::uint32_t n) {
    return static_cast<std::uint32_t>(((next() >> 32) * static_cast<std::uint64_t>(n)) >> 32);
  }

 private:
  std::uint64_t state_;
};

}  // namespace partgrasp
