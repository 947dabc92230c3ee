// The closed loop in real SUMO with the shipped configuration (configs/default.yaml as the application loads
// it: the student and its calibration, the YAML's planner, MPC, pipeline, vehicle, driver and response
// settings): the pipeline completes the lane change of a swap and of a merge, without collisions, within the
// MPC's bounds, and fills the log's planner columns and the prediction log. Also the target's answers to a
// cut-in (yield, contest) and the sumo_driver reference.
#include "iaplan/experiment/app_config.hpp"
#include "iaplan/pipeline/pipeline_policy.hpp"
#include "iaplan/pipeline/predictors.hpp"
#include "iaplan/sim/episode.hpp"
#include "iaplan/vehicle/bicycle.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>

namespace iaplan {
namespace {

std::string source(const std::string& relative) { return std::string(IAPLAN_SOURCE_DIR) + "/" + relative; }

// configs/default.yaml, loaded once as `iaplan` loads it.
const experiment::AppConfig& shipped() {
  static const experiment::AppConfig config =
      experiment::load_app_config(std::string(IAPLAN_CONFIG_DIR) + "/default.yaml");
  return config;
}

// The shipped simulation settings with the encounter these tests need.
sim::SimConfig highway(const std::string& kind) {
  sim::SimConfig c = shipped().sim;
  c.scenario.sumocfg = source("sumo_scenarios/highway3/highway_high.sumocfg");
  c.scenario.duration_s = 16.0;
  c.encounter.kind = kind;
  c.encounter.gap_m = {-15.0, -15.0};  // the target behind the AV: room to cut in ahead of it
  c.encounter.speed_factor = {0.8, 0.8};
  c.encounter.ego_trigger_s = {2.0, 2.0};
  c.encounter.target_trigger_s = {6.0, 6.0};
  c.driver.sigma = {0.0, 0.0};
  return c;
}

/// Records every command and state the wrapped policy sees, to check the MPC's bounds afterwards.
class Recorder final : public sim::AvPolicy {
 public:
  explicit Recorder(sim::AvPolicy& inner) : inner_(inner) {}
  void reset() override {
    inner_.reset();
    steps.clear();
  }
  sim::AvCommand step(const sim::AvObservation& obs) override {
    sim::AvCommand cmd = inner_.step(obs);
    steps.push_back({obs.av, cmd.input});
    return cmd;
  }
  struct Step {
    vehicle::State state;
    vehicle::Input input;
  };
  std::vector<Step> steps;

 private:
  sim::AvPolicy& inner_;
};

// The pipeline policy exactly as `iaplan` builds it from configs/default.yaml (experiment::make_policy).
std::unique_ptr<pipeline::PipelinePolicy> shipped_pipeline() {
  const experiment::AppConfig& c = shipped();
  EXPECT_EQ(c.pipeline.predictor, "student");
  return std::make_unique<pipeline::PipelinePolicy>(
      c.pipeline, c.planner, c.mpc, c.sim.vehicle,
      pipeline::load_predictor(c.pipeline.predictor, c.predictors.at(c.pipeline.predictor), c.training.threads),
      pipeline::load_predictor("cv", c.predictors.at("cv")));
}

void expect_closed_loop_lane_change(const std::string& kind) {
  const sim::SimConfig c = highway(kind);
  auto pipeline = shipped_pipeline();
  Recorder recorder(*pipeline);
  const sim::EpisodeResult r = sim::run_episode(c, 0, &recorder);
  ASSERT_EQ(r.status, sim::EpisodeStatus::kOk) << r.reason;
  EXPECT_EQ(r.spec.kind, kind);
  EXPECT_TRUE(r.ego_lane_change_done);
  EXPECT_TRUE(r.collisions.empty());
  EXPECT_FALSE(r.metrics.collision);
  EXPECT_GT(r.metrics.min_distance_m, 0.5);
  EXPECT_LT(r.max_av_pose_error_m, 1e-3);
  // Every MPC bound (Eq. 19b–e) on the commands and the states they were computed from.
  const vehicle::VehicleParams& p = shipped().sim.vehicle;
  ASSERT_GT(recorder.steps.size(), 100u);
  for (const auto& s : recorder.steps) {
    EXPECT_LE(s.input.ax_mps2, p.max_accel_mps2 + 1e-9);
    EXPECT_GE(s.input.ax_mps2, p.min_accel_mps2 - 1e-9);
    EXPECT_LE(std::abs(s.input.steer_rad), p.max_steer_rad + 1e-9);
    EXPECT_LE(std::abs(s.state.yaw_rate_radps), vehicle::yaw_rate_limit_radps(s.state.vx_mps, p) + 1e-6);
    EXPECT_LE(std::abs(vehicle::front_slip_rad(s.state, s.input, p)), vehicle::front_slip_limit_rad(p) + 1e-3);
    EXPECT_LE(std::abs(vehicle::rear_slip_rad(s.state, p)), vehicle::rear_slip_limit_rad(p) + 1e-3);
  }
  EXPECT_EQ(pipeline->statistics().replans, static_cast<int>(recorder.steps.size() + 1) / 2);
  // The log's planner columns on the AV's rows (after its first decision) and the prediction log.
  int av_rows = 0;
  for (const VehicleRecord& row : r.rows) {
    if (row.role != Role::kAv || row.time_s < 0.15) {
      continue;
    }
    ++av_rows;
    EXPECT_GT(row.candidates, 1);
    EXPECT_GE(row.selected_candidate, 0);
    EXPECT_GE(row.feasible_candidates, 0);
    EXPECT_TRUE(std::isfinite(row.tracking_error_m));
    EXPECT_FALSE(row.mpc_status.empty());
    EXPECT_FALSE(row.planner_status.empty());
    EXPECT_GE(row.rejected_safety_distance, 0);
  }
  EXPECT_GT(av_rows, 100);
  ASSERT_FALSE(r.predictions.empty());
  EXPECT_EQ(r.predictions.front().second.regions.size(), static_cast<std::size_t>(kHorizonPoints));
  EXPECT_EQ(r.predictions.front().second.hdv_id, kTargetId);
  EXPECT_NEAR(r.predictions[1].first - r.predictions[0].first, 0.2, 1e-9);
}

TEST(PipelineSumo, CompletesTheLaneChangeOfASwap) { expect_closed_loop_lane_change("swap"); }

TEST(PipelineSumo, CompletesTheLaneChangeOfAMerge) { expect_closed_loop_lane_change("merge"); }

TEST(PipelineSumo, ReachesTheAskedLaneWhereLaneIndicesShiftAlongTheRoute) {
  // lanedrop: a lane is added on the right from 304 m, so every through lane's SUMO index is one higher
  // there. The AV is asked to change lanes inside that section; it must reach the lane it was asked for
  // (same centre offset), not the lane that now carries that index.
  sim::SimConfig c = highway("swap");
  c.scenario.sumocfg = source("sumo_scenarios/lanedrop/lanedrop.sumocfg");
  c.scenario.duration_s = 12.0;
  c.encounter.start_s_m = {250.0, 250.0};
  c.encounter.ego_trigger_s = {3.0, 3.0};
  auto pipeline = shipped_pipeline();
  const sim::EpisodeResult r = sim::run_episode(c, 1, pipeline.get());
  ASSERT_EQ(r.status, sim::EpisodeStatus::kOk) << r.reason;
  ASSERT_FALSE(r.road.sections.empty());
  const double asked_d_m = r.road.lane(c.encounter.start_s_m.min, r.spec.ego_target_lane).centre_d_m;
  const VehicleRecord* last = nullptr;
  for (const VehicleRecord& row : r.rows) {
    if (row.role == Role::kAv) {
      last = &row;
    }
  }
  ASSERT_NE(last, nullptr);
  const Frenet end = r.road.reference.to_frenet({last->x_m, last->y_m});
  ASSERT_GT(end.s_m, r.road.sections[0].s_begin_m);
  EXPECT_NEAR(end.d_m, asked_d_m, 0.5);
  EXPECT_TRUE(r.ego_lane_change_done);
  EXPECT_FALSE(r.metrics.collision);
}

// The target's answer to the scripted AV cutting in 12 m ahead of it.
sim::EpisodeResult cut_in(double yield, double contest) {
  sim::SimConfig c = highway("swap");
  c.encounter.gap_m = {-12.0, -12.0};
  c.encounter.target_trigger_s = {1000.0, 1000.0};
  c.driver.speed_factor = {0.8, 0.8};
  c.av_response.target_response.yield_probability = yield;
  c.av_response.target_response.contest_probability = contest;
  c.av_response.target_response.reaction_s = {0.5, 0.5};
  c.av_response.target_response.duration_s = {3.0, 3.0};
  return sim::run_episode(c, 0, nullptr);
}

double target_speed_at(const sim::EpisodeResult& r, double t) {
  for (const VehicleRecord& row : r.rows) {
    if (row.vehicle_id == kTargetId && std::abs(row.time_s - t) < 1e-6) {
      return row.vx_mps;
    }
  }
  return std::nan("");
}

TEST(PipelineSumo, TargetYieldsOrContestsWhenTheAvCutsIn) {
  const sim::EpisodeResult none = cut_in(0.0, 0.0);
  const sim::EpisodeResult yields = cut_in(1.0, 0.0);
  const sim::EpisodeResult contests = cut_in(0.0, 1.0);
  for (const auto* r : {&none, &yields, &contests}) {
    ASSERT_EQ(r->status, sim::EpisodeStatus::kOk) << r->reason;
  }
  // Before the cut-in (trigger at 2 s) the three are the same episode.
  EXPECT_DOUBLE_EQ(target_speed_at(none, 1.5), target_speed_at(contests, 1.5));
  // 2.5 s into the answer: the contesting target is faster, the yielding one slower than the indifferent one.
  const double t = 5.0;
  EXPECT_GT(target_speed_at(contests, t), target_speed_at(none, t) + 1.0);
  EXPECT_LT(target_speed_at(yields, t), target_speed_at(none, t) - 0.3);
}

TEST(PipelineSumo, AYieldEndsWhenTheAvAbortsBehindTheTarget) {
  // configs/merge.yaml, episode 23 (110 km/h) with its own student, as `iaplan experiment` runs it: the AV noses
  // in ahead of the yielding target, aborts and ends up behind it. SUMO's openGap counts its duration only once
  // the gap is reached, which never happens with the reference behind: the target used to brake to a stop and
  // stand there for the rest of the episode, the AV stopped behind it at its lane's end. The yield now ends
  // with its drawn duration (2–4 s after its reaction).
  experiment::AppConfig c = experiment::load_app_config(std::string(IAPLAN_CONFIG_DIR) + "/merge.yaml");
  c.sim.scenario.sumocfg = source("sumo_scenarios/merge/merge_high.sumocfg");
  experiment::set_policy(c, "pipeline", "test");
  const std::unique_ptr<sim::AvPolicy> policy = experiment::make_policy(c);
  const sim::EpisodeResult r = sim::run_episode(c.sim, 23, policy.get());
  ASSERT_EQ(r.status, sim::EpisodeStatus::kOk) << r.reason;
  double slowest_after_10s = 1e9;
  for (const VehicleRecord& row : r.rows) {
    if (row.vehicle_id == kTargetId && row.time_s > 10.0) {
      slowest_after_10s = std::min(slowest_after_10s, row.vx_mps);
    }
  }
  EXPECT_GT(slowest_after_10s, 5.0) << "the target stands in the target lane";
  EXPECT_TRUE(r.metrics.merge_success);
}

TEST(PipelineSumo, SumoDriverReferenceChangesLanesWithSumosModels) {
  sim::SimConfig c = highway("swap");
  c.encounter.av_driver = "sumo";
  c.encounter.gap_m = {-40.0, -40.0};
  const sim::EpisodeResult r = sim::run_episode(c, 0, nullptr);
  ASSERT_EQ(r.status, sim::EpisodeStatus::kOk) << r.reason;
  EXPECT_TRUE(r.ego_lane_change_done);
  EXPECT_TRUE(r.metrics.lane_change_completed);
  EXPECT_TRUE(std::isnan(r.metrics.rms_tracking_error_m));  // no reference to track
  for (const VehicleRecord& row : r.rows) {
    if (row.vehicle_id == kEgoId) {
      ASSERT_EQ(row.role, Role::kAv);
      EXPECT_EQ(row.mpc_status, "sumo_driver");
    }
  }
}

}  // namespace
}  // namespace iaplan
