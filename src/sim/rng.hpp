#pragma once
// The episode RNG: splitmix64 seeded from (run seed, episode index). Own distributions so that results do
// not depend on the standard library's implementation of <random>'s distributions.

#include <cstdint>

namespace iaplan::sim {

class EpisodeRng {
 public:
  EpisodeRng(std::uint64_t run_seed, std::uint64_t index) : state_(mix(run_seed * 0x9E3779B97F4A7C15ULL + index)) {}

  std::uint64_t next() {
    state_ += 0x9E3779B97F4A7C15ULL;
    return mix(state_);
  }
  /// Uniform in [0, 1).
  double unit() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * unit(); }
  /// Uniform integer in [lo, hi].
  int integer(int lo, int hi) { return lo + static_cast<int>(next() % static_cast<std::uint64_t>(hi - lo + 1)); }

 private:
  static std::uint64_t mix(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  std::uint64_t state_;
};

}  // namespace iaplan::sim
