#include "iaplan/common/statistics.hpp"

#include <algorithm>
#include <iterator>
#include <cmath>
#include <limits>

namespace iaplan {
namespace {

// splitmix64: small, fast and the same on every platform.
class SplitMix {
 public:
  explicit SplitMix(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }

 private:
  std::uint64_t state_;
};

double quantile_sorted(const std::vector<double>& sorted, double q) {
  const double pos = q * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (pos - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

}  // namespace

Estimate wilson_interval(int successes, int n, double z) {
  Estimate e;
  e.n = n;
  if (n <= 0) {
    e.high = 1.0;
    return e;
  }
  const double p = static_cast<double>(successes) / n;
  const double z2 = z * z;
  const double denom = 1.0 + z2 / n;
  const double centre = (p + z2 / (2.0 * n)) / denom;
  const double half = z * std::sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n)) / denom;
  e.value = p;
  e.low = std::max(0.0, centre - half);
  e.high = std::min(1.0, centre + half);
  return e;
}

Estimate bootstrap_mean(const std::vector<double>& values, int resamples, std::uint64_t seed, double level) {
  std::vector<double> x;
  x.reserve(values.size());
  std::copy_if(values.begin(), values.end(), std::back_inserter(x), [](double v) { return std::isfinite(v); });
  Estimate e;
  e.n = static_cast<int>(x.size());
  if (x.empty()) {
    e.value = e.low = e.high = std::numeric_limits<double>::quiet_NaN();
    return e;
  }
  double sum = 0.0;
  for (double v : x) {
    sum += v;
  }
  e.value = sum / static_cast<double>(x.size());
  SplitMix rng(seed);
  std::vector<double> means(static_cast<std::size_t>(std::max(1, resamples)));
  for (double& m : means) {
    double s = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      s += x[rng.next() % x.size()];
    }
    m = s / static_cast<double>(x.size());
  }
  std::sort(means.begin(), means.end());
  e.low = quantile_sorted(means, 0.5 * (1.0 - level));
  e.high = quantile_sorted(means, 1.0 - 0.5 * (1.0 - level));
  return e;
}

}  // namespace iaplan
