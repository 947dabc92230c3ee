// Counterfactual branches in real SUMO (pipeline/counterfactual.hpp): a replay of the driven motion is the
// unbranched episode, and the what-if of a cut-in against lane keeping, predicted by the shipped teacher and
// re-simulated by SUMO.
//
// The scene (one fixed encounter, not searched for): a swap on the 110 km/h highway with the target HDV 12 m
// behind the AV (7.5 m between the boxes) in the lane the AV is asked to move into, both at 0.8 × the limit,
// and the target's driver wanting that same speed (speedFactor 0.8, sigma 0), so nothing happens unless the
// AV moves. The target's own lane change is requested only after the window (t = 15 s) and it has no scripted
// cut-in answer (yield/contest probabilities 0), so what it does in the window is SUMO's car following (with
// the AV response profile) reacting to the AV. A lane change of the AV at its request (t_b = 3.5 s) puts it
// in front of the target at well under the target's headway: a cut-in it must brake for, without a collision.
// (A first version, with the target 35 m behind and 8 m/s faster, ended the cut-in in a collision in SUMO,
// which is not a braking response; docs/results.md reports what the teacher predicted there.)
#include "iaplan/data/episode_csv.hpp"
#include "iaplan/pipeline/counterfactual.hpp"
#include "iaplan/pipeline/pipeline_policy.hpp"
#include "iaplan/pipeline/predictors.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

namespace iaplan {
namespace {

std::string source(const std::string& relative) { return std::string(IAPLAN_SOURCE_DIR) + "/" + relative; }

sim::SimConfig cut_in_scene() {
  sim::SimConfig c;
  c.scenario.sumocfg = source("sumo_scenarios/highway3/highway_high.sumocfg");
  c.scenario.duration_s = 12.0;
  c.encounter.kind = "swap";
  c.encounter.gap_m = {-12.0, -12.0};
  c.encounter.speed_factor = {0.8, 0.8};
  c.encounter.ego_trigger_s = {3.5, 3.5};
  c.encounter.target_trigger_s = {15.0, 15.0};
  c.driver.sigma = {0.0, 0.0};
  c.driver.speed_factor = {0.8, 0.8};
  return c;
}

std::unique_ptr<pipeline::PipelinePolicy> shipped_pipeline() {
  const pipeline::PredictorFiles teacher{source("models/teacher.pt"), source("models/teacher.calibration.json")};
  const pipeline::PredictorFiles cv{"", source("models/cv.calibration.json")};
  control::MpcConfig mpc;  // no wall clock decides: the two pipeline runs below cannot differ by timing
  return std::make_unique<pipeline::PipelinePolicy>(
      pipeline::PipelineConfig{}, plan::PlannerConfig{}, mpc, vehicle::VehicleParams{},
      pipeline::load_predictor("teacher", teacher), pipeline::load_predictor("cv", cv));
}

/// The log rows of one vehicle up to `until_s`, as CSV text (every column).
std::string rows_of(const std::vector<VehicleRecord>& rows, const std::string& id, double until_s) {
  std::vector<VehicleRecord> out;
  for (const VehicleRecord& r : rows) {
    if (r.vehicle_id == id && r.time_s <= until_s + 1e-9) {
      out.push_back(r);
    }
  }
  return data::episode_csv(out);
}

const pipeline::BranchPlan* find_plan(const pipeline::CounterfactualScene& scene, const std::string& description) {
  for (const auto& p : scene.plans) {
    if (p.description == description) {
      return &p;
    }
  }
  return nullptr;
}

/// The unbranched episode with `policy` (null: scripted) against the branch that replays the recorded motion.
void expect_driven_branch_reproduces_the_episode(sim::AvPolicy* policy) {
  const sim::SimConfig c = cut_in_scene();
  const pipeline::CounterfactualOptions options;
  const double t_b = pipeline::branch_time_s(c, 0, options);
  EXPECT_NEAR(t_b, 3.5, 1e-9);
  // The unbranched episode: the policy drives the whole episode, nothing recorded or replayed.
  const sim::EpisodeResult unbranched = sim::run_episode(c, 0, policy);
  ASSERT_EQ(unbranched.status, sim::EpisodeStatus::kOk) << unbranched.reason;
  // The reference run records the same policy's commands; the branch replays them before and after t_b.
  pipeline::CommandLog commands;
  const pipeline::BranchOutcome reference = pipeline::run_reference(c, 0, policy, t_b, commands);
  ASSERT_TRUE(reference.ok) << reference.reason;
  pipeline::BranchPlan driven;
  driven.kind = "driven";
  const pipeline::BranchOutcome replay =
      pipeline::run_branch(c, 0, commands, t_b, driven, reference.av_at_branch, options);
  ASSERT_TRUE(replay.ok) << replay.reason;
  const double end = replay.episode.simulated_s;
  EXPECT_NEAR(end, t_b + 5.1, 1e-6);
  EXPECT_EQ(rows_of(replay.episode.rows, kTargetId, end), rows_of(unbranched.rows, kTargetId, end));
  // The AV itself went the same way (its rows differ only in the policy's diagnostics columns).
  int av_rows = 0;
  for (const VehicleRecord& r : replay.episode.rows) {
    if (r.vehicle_id != kEgoId) {
      continue;
    }
    ++av_rows;
    const auto match = std::find_if(unbranched.rows.begin(), unbranched.rows.end(), [&](const VehicleRecord& u) {
      return u.vehicle_id == kEgoId && std::abs(u.time_s - r.time_s) < 1e-9;
    });
    ASSERT_NE(match, unbranched.rows.end());
    EXPECT_EQ(r.x_m, match->x_m);
    EXPECT_EQ(r.y_m, match->y_m);
  }
  EXPECT_EQ(av_rows, static_cast<int>(std::lround(end / 0.1)));
}

TEST(Counterfactual, BranchWithTheDrivenMotionReproducesTheUnbranchedEpisode) {
  auto pipeline = shipped_pipeline();
  expect_driven_branch_reproduces_the_episode(pipeline.get());
  expect_driven_branch_reproduces_the_episode(nullptr);
}

TEST(Counterfactual, CutInMakesTheTargetBrakeInThePredictionAndInSumo) {
  const sim::SimConfig c = cut_in_scene();
  // The scripted policy keeps the AV in its lane up to its request; the branches start there.
  const pipeline::CounterfactualScene scene =
      pipeline::run_scene(c, 0, nullptr, plan::PlannerConfig{}, {}, /*keep_rows=*/true);
  ASSERT_TRUE(scene.ok) << scene.reason;
  const pipeline::BranchPlan* keep = find_plan(scene, "lane_keep dv+0");
  const pipeline::BranchPlan* cut_in = find_plan(scene, "lane_change dv+0 delay0.0");
  ASSERT_NE(keep, nullptr);
  ASSERT_NE(cut_in, nullptr);
  const auto k_keep = static_cast<std::size_t>(keep - scene.plans.data());
  const auto k_cut = static_cast<std::size_t>(cut_in - scene.plans.data());
  const pipeline::BranchOutcome& truth_keep = scene.branches[k_keep];
  const pipeline::BranchOutcome& truth_cut = scene.branches[k_cut];
  ASSERT_TRUE(truth_keep.ok) << truth_keep.reason;
  ASSERT_TRUE(truth_cut.ok) << truth_cut.reason;

  // It is a cut-in: the target is behind the AV at t_b, in the lane the plan ends in, and the AV gets there.
  const RoadState& target_now = scene.reference.scene.hdv_history[kHistoryPoints - 1];
  EXPECT_LT(target_now.s_m, -5.0);
  EXPECT_NEAR(target_now.d_m, cut_in->candidate->target_d_m, 0.5);
  EXPECT_NEAR(truth_cut.av_future.back().d_m, cut_in->candidate->target_d_m, 0.3);
  EXPECT_LT(truth_cut.av_tracking_rms_m, 0.3);
  EXPECT_LT(truth_keep.av_tracking_rms_m, 0.3);

  // The branches share everything before t_b; after it the cut-in changes what the target does.
  const double t_b = scene.t_branch_s;
  const double end = truth_cut.episode.simulated_s;
  EXPECT_EQ(rows_of(truth_cut.episode.rows, kTargetId, t_b), rows_of(truth_keep.episode.rows, kTargetId, t_b));
  EXPECT_NE(rows_of(truth_cut.episode.rows, kTargetId, end), rows_of(truth_keep.episode.rows, kTargetId, end));
  EXPECT_FALSE(truth_cut.collision);

  // SUMO: behind the cut-in the target brakes harder and covers less road in the 5 s.
  const double true_keep_s = truth_keep.target_future.back().s_m;
  const double true_cut_s = truth_cut.target_future.back().s_m;
  EXPECT_GT(truth_cut.target_max_decel_mps2, truth_keep.target_max_decel_mps2 + 0.5);
  EXPECT_LT(true_cut_s, true_keep_s - 2.0);

  // The teacher, asked the planner's what-if question at t_b, predicts the same direction.
  const pipeline::PredictorFiles teacher{source("models/teacher.pt"), ""};
  const auto model = pipeline::load_predictor("teacher", teacher);
  const pipeline::ScenePrediction predicted = pipeline::predict_scene(scene, *model);
  ASSERT_TRUE(predicted.ok) << predicted.message;
  const double predicted_keep_s = predicted.paths[k_keep].back().s_m;
  const double predicted_cut_s = predicted.paths[k_cut].back().s_m;
  std::printf(
      "target s at 5 s: SUMO keep %.2f cut-in %.2f (max decel %.2f / %.2f m/s2, collision %d); teacher keep %.2f "
      "cut-in %.2f [m]\n",
      true_keep_s, true_cut_s, truth_keep.target_max_decel_mps2, truth_cut.target_max_decel_mps2,
      truth_cut.collision ? 1 : 0, predicted_keep_s, predicted_cut_s);
  EXPECT_LT(predicted_cut_s, predicted_keep_s - 0.5);
}

}  // namespace
}  // namespace iaplan
