#pragma once
// Confidence intervals for the experiment's summary: Wilson intervals for rates, percentile bootstrap
// intervals for means (own seeded RNG, so a summary is reproducible bit for bit).

#include <cstdint>
#include <vector>

namespace iaplan {

/// An estimate with a two-sided interval.
struct Estimate {
  double value = 0.0;
  double low = 0.0;
  double high = 0.0;
  int n = 0;  ///< observations behind it
};

/// Wilson score interval of a binomial rate `successes` / `n` at the normal quantile z (1.96: 95 %).
/// n = 0 gives value 0 and the interval [0, 1].
Estimate wilson_interval(int successes, int n, double z = 1.959963984540054);

/// Mean of `values` with a percentile bootstrap interval (`resamples` resamples with replacement,
/// confidence `level`), deterministic for `seed`. NaN entries are ignored; no finite value gives NaN.
Estimate bootstrap_mean(const std::vector<double>& values, int resamples, std::uint64_t seed, double level = 0.95);

}  // namespace iaplan
