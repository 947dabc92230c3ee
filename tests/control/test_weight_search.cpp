#include "iaplan/control/weight_search.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/config/reader.hpp"
#include "iaplan/plan/planner.hpp"

#include <gtest/gtest.h>

namespace iaplan::control {
namespace {

MpcConfig untimed() { return MpcConfig{}; }

TEST(WeightSearch, ReferenceLaneChangeMetrics) {
  WeightSearchConfig s;
  s.duration_s = 7.0;
  const LaneChangeMetrics good = run_reference_lane_change(untimed(), vehicle::VehicleParams{}, s, 20.0);
  EXPECT_EQ(good.steps, 70);
  EXPECT_EQ(good.fallbacks, 0);
  EXPECT_LE(good.rms_lateral_error_m, 0.10);
  EXPECT_GT(good.max_abs_steer_rad, 0.0);
  EXPECT_GT(good.mean_steer_rate_sq, 0.0);
  // Weak lateral tracking weight against a heavy steering penalty: visibly worse tracking.
  MpcConfig weak = untimed();
  weak.weight_y = 0.3;
  weak.weight_steer = 1000.0;
  const LaneChangeMetrics bad = run_reference_lane_change(weak, vehicle::VehicleParams{}, s, 20.0);
  EXPECT_GT(bad.rms_lateral_error_m, 2.0 * good.rms_lateral_error_m);
}

TEST(WeightSearch, SearchKeepsScaleAndReturnsBestTrial) {
  WeightSearchConfig s;
  s.speeds_mps = {20.0};
  s.duration_s = 6.0;
  s.max_evaluations = 6;
  const WeightSearchResult r = search_mpc_weights(untimed(), vehicle::VehicleParams{}, s);
  ASSERT_FALSE(r.trials.empty());
  EXPECT_LE(static_cast<int>(r.trials.size()), 6);
  EXPECT_FALSE(r.status.empty());
  EXPECT_DOUBLE_EQ(r.trials[0].weight_vx, 30.0);
  EXPECT_DOUBLE_EQ(r.trials[0].weight_steer, 0.1);
  ASSERT_GE(r.best, 0);
  for (const WeightTrial& t : r.trials) {
    EXPECT_DOUBLE_EQ(t.weight_x, 300.0);
  }
  // Each trial records what its weights do: the best trial's weights, run again outside the search, give its
  // recorded tracking error and fallbacks (a trial that stored other weights than it ran would not).
  const WeightTrial& best = r.trials[static_cast<std::size_t>(r.best)];
  MpcConfig again = untimed();
  again.weight_vx = best.weight_vx;
  again.weight_x = best.weight_x;
  again.weight_y = best.weight_y;
  again.weight_ax = best.weight_ax;
  again.weight_steer = best.weight_steer;
  const LaneChangeMetrics m = run_reference_lane_change(again, vehicle::VehicleParams{}, s, 20.0);
  EXPECT_NEAR(m.rms_lateral_error_m, best.rms_lateral_error_m, 1e-12);
  EXPECT_EQ(m.fallbacks, best.fallbacks);
  EXPECT_LT(best.rms_lateral_error_m, 0.2);
}

TEST(WeightSearch, ConfigLoadNamesBadKeys) {
  auto doc = config::Document::from_string("tune_mpc:\n  algorithm: genetic\n  speeds_mps: []\n", "t.yaml");
  WeightSearchConfig c;
  load(doc.root().section("tune_mpc"), c);
  try {
    doc.finish();
    FAIL();
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("tune_mpc.algorithm"), std::string::npos) << m;
    EXPECT_NE(m.find("tune_mpc.speeds_mps"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace iaplan::control
