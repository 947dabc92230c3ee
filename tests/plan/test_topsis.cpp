#include "iaplan/plan/topsis.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace iaplan::plan {
namespace {

using K = CriterionKind;

// Hwang & Yoon (1981), fighter-aircraft selection: 4 aircraft, 6 criteria (maximum speed, ferry range,
// maximum payload, purchase cost [cost], reliability, manoeuvrability), weights (0.2, 0.1, 0.1, 0.1, 0.2, 0.3).
// Expected closeness computed by hand from the definition (vector normalisation); the book reports
// C = 0.643, 0.268, 0.613, ... with A1 ranked first.
TEST(Topsis, HwangYoonFighterAircraft) {
  const std::vector<std::vector<double>> x = {{2.0, 1500, 20000, 5.5, 5, 9},
                                              {2.5, 2700, 18000, 6.5, 3, 5},
                                              {1.8, 2000, 21000, 4.5, 7, 7},
                                              {2.2, 1800, 20000, 5.0, 5, 5}};
  const TopsisResult r = topsis(x, {0.2, 0.1, 0.1, 0.1, 0.2, 0.3},
                                {K::kBenefit, K::kBenefit, K::kBenefit, K::kCost, K::kBenefit, K::kBenefit});
  ASSERT_EQ(r.closeness.size(), 4u);
  EXPECT_NEAR(r.closeness[0], 0.6433, 1e-4);
  EXPECT_NEAR(r.closeness[1], 0.2684, 1e-4);
  EXPECT_NEAR(r.closeness[2], 0.6135, 1e-4);
  EXPECT_NEAR(r.closeness[3], 0.3123, 1e-4);
  EXPECT_EQ(r.best, 0);
}

// Sennaroğlu's lecture example: alternatives (17, 12), (10, 9), (8, 6), weights 0.714 and 0.286; the
// published weighted normalised matrix is [[0.5703, 0.2124], [0.3355, 0.1593], [0.2684, 0.1062]].
TEST(Topsis, SennarogluWeightedMatrixAndDominance) {
  const TopsisResult r = topsis({{17, 12}, {10, 9}, {8, 6}}, {0.714, 0.286}, {K::kBenefit, K::kBenefit});
  const double expected[3][2] = {{0.5703, 0.2124}, {0.3355, 0.1593}, {0.2684, 0.1062}};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 2; ++j) {
      EXPECT_NEAR(r.weighted[i][j], expected[i][j], 1e-4);
    }
  }
  // The first alternative dominates (ideal), the last is dominated (anti-ideal).
  EXPECT_NEAR(r.closeness[0], 1.0, 1e-12);
  EXPECT_NEAR(r.closeness[2], 0.0, 1e-12);
  // Middle: D+ = |(0.5703−0.3355, 0.2124−0.1593)|, D− = |(0.3355−0.2684, 0.1593−0.1062)|, by hand.
  const double dp = std::hypot(0.5703 - 0.3355, 0.2124 - 0.1593);
  const double dm = std::hypot(0.3355 - 0.2684, 0.1593 - 0.1062);
  EXPECT_NEAR(r.closeness[1], dm / (dp + dm), 2e-4);
}

TEST(Topsis, CostCriteriaPreferLowValues) {
  const TopsisResult r = topsis({{3.0, 1.0}, {1.0, 1.0}, {2.0, 1.0}}, {1.0, 1.0}, {K::kCost, K::kCost});
  EXPECT_EQ(r.best, 1);
  EXPECT_NEAR(r.closeness[1], 1.0, 1e-12);
  EXPECT_NEAR(r.closeness[0], 0.0, 1e-12);
  EXPECT_NEAR(r.closeness[2], 0.5, 1e-12);
  // Scaling a column or all weights does not change the ranking (vector normalisation).
  const TopsisResult s = topsis({{300.0, 1.0}, {100.0, 1.0}, {200.0, 1.0}}, {5.0, 5.0}, {K::kCost, K::kCost});
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(s.closeness[i], r.closeness[i], 1e-12);
  }
}

TEST(Topsis, DegenerateCasesGiveNoNaN) {
  // One alternative.
  const TopsisResult one = topsis({{0.3, 0.0, 2.0}}, {1, 1, 1}, {K::kCost, K::kCost, K::kCost});
  EXPECT_EQ(one.best, 0);
  EXPECT_EQ(one.closeness[0], 1.0);
  // A zero column does not discriminate.
  const TopsisResult zero = topsis({{0.0, 2.0}, {0.0, 1.0}}, {1, 1}, {K::kCost, K::kCost});
  EXPECT_EQ(zero.best, 1);
  EXPECT_EQ(zero.weighted[0][0], 0.0);
  for (double c : zero.closeness) {
    EXPECT_FALSE(std::isnan(c));
  }
  // Identical alternatives: all closeness 1, the first wins.
  const TopsisResult same = topsis({{1.0, 2.0}, {1.0, 2.0}, {1.0, 2.0}}, {1, 1}, {K::kCost, K::kCost});
  EXPECT_EQ(same.best, 0);
  for (double c : same.closeness) {
    EXPECT_EQ(c, 1.0);
  }
  // All-zero matrix and zero weights.
  const TopsisResult z = topsis({{0.0, 0.0}, {0.0, 0.0}}, {0.0, 0.0}, {K::kCost, K::kCost});
  EXPECT_EQ(z.best, 0);
  EXPECT_FALSE(std::isnan(z.closeness[1]));
  EXPECT_EQ(topsis({}, {1.0}, {K::kCost}).best, -1);
}

}  // namespace
}  // namespace iaplan::plan
