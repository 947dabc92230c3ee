// Confidence intervals of the experiment summary: known answers and properties.
#include "iaplan/common/statistics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace iaplan {
namespace {

TEST(Statistics, WilsonIntervalKnownAnswers) {
  // Published values (e.g. Newcombe 1998, Table I): 0/10 → [0, 0.2775], 5/10 → [0.2366, 0.7634],
  // 81/263 → [0.2553, 0.3662].
  const Estimate none = wilson_interval(0, 10);
  EXPECT_DOUBLE_EQ(none.value, 0.0);
  EXPECT_DOUBLE_EQ(none.low, 0.0);
  EXPECT_NEAR(none.high, 0.2775, 5e-5);
  const Estimate half = wilson_interval(5, 10);
  EXPECT_NEAR(half.low, 0.2366, 5e-5);
  EXPECT_NEAR(half.high, 0.7634, 5e-5);
  const Estimate n = wilson_interval(81, 263);
  EXPECT_NEAR(n.low, 0.2553, 5e-5);
  EXPECT_NEAR(n.high, 0.3662, 5e-5);
  // With no violations in 500 episodes the upper bound is still above zero (the "rule of three" ~ 3/n).
  EXPECT_NEAR(wilson_interval(0, 500).high, 0.0076, 2e-4);
}

TEST(Statistics, BootstrapMeanIntervalMatchesTheNormalApproximation) {
  std::mt19937 rng(3);
  std::normal_distribution<double> z(10.0, 2.0);
  std::vector<double> x(2000);
  for (double& v : x) {
    v = z(rng);
  }
  const Estimate e = bootstrap_mean(x, 2000, 1);
  double mean = 0.0;
  for (double v : x) {
    mean += v / static_cast<double>(x.size());
  }
  EXPECT_NEAR(e.value, mean, 1e-12);
  const double half = 1.96 * 2.0 / std::sqrt(2000.0);
  EXPECT_NEAR(e.high - e.low, 2.0 * half, 0.15 * half);
  EXPECT_LT(e.low, mean);
  EXPECT_GT(e.high, mean);
  // Deterministic for a seed, different for another.
  EXPECT_EQ(bootstrap_mean(x, 500, 7).low, bootstrap_mean(x, 500, 7).low);
  EXPECT_NE(bootstrap_mean(x, 500, 7).low, bootstrap_mean(x, 500, 8).low);
}

TEST(Statistics, BootstrapIgnoresNanAndHandlesDegenerateInput) {
  const Estimate constant = bootstrap_mean({2.0, 2.0, std::nan(""), 2.0}, 100, 1);
  EXPECT_EQ(constant.n, 3);
  EXPECT_DOUBLE_EQ(constant.low, 2.0);
  EXPECT_DOUBLE_EQ(constant.high, 2.0);
  EXPECT_TRUE(std::isnan(bootstrap_mean({std::nan("")}, 100, 1).value));
}

}  // namespace
}  // namespace iaplan
