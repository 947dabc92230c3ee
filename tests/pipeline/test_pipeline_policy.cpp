// The closed-loop policy without SUMO: observations built by hand on a straight 3-lane road, the plant
// integrated here. Each failure path is forced once: no feasible candidate, MPC deadline, failed prediction.
#include "iaplan/common/error.hpp"
#include "iaplan/pipeline/pipeline_policy.hpp"
#include "iaplan/plan/constant_velocity_predictor.hpp"
#include "iaplan/uq/calibration.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <memory>

namespace iaplan::pipeline {
namespace {

constexpr double kLane = 3.5;
constexpr double kDt = 0.1;

RoadGeometry three_lane_road() {
  RoadGeometry road;
  road.reference = ReferenceLine::straight({0.0, 0.0}, 0.0, 3000.0);
  for (int i = 0; i < 3; ++i) {
    road.lanes.push_back({i, kLane, (i + 0.5) * kLane, 30.0});
  }
  return road;
}

std::vector<StepUncertainty> small_regions() {
  std::vector<Covariance2> cov;
  for (int k = 0; k < kHorizonPoints; ++k) {
    const double t = (k + 1) * kPredictorStep_s;
    cov.push_back({0.05 + 0.1 * t * t, 0.0, 0.01 + 0.005 * t * t});
  }
  return uq::gaussian_regions(cov, 0.95);
}

/// A vehicle driving at constant speed along a lane (its past is its constant-speed extrapolation).
struct Hdv {
  std::string id;
  double s_m;
  double d_m;
  double v_mps;
};

/// Builds the observation the co-simulation would give: the AV from its plant state and the given
/// constant-speed HDVs, histories at 5 Hz in the AV's predictor frame.
sim::AvObservation observe(const RoadGeometry& road, const vehicle::State& av, double t,
                           const std::deque<RoadState>& av_history, const std::vector<Hdv>& hdvs, int target_lane,
                           bool requested) {
  sim::AvObservation obs;
  obs.time_s = t;
  obs.av = av;
  obs.av_frenet = road.reference.to_frenet({av.x_m, av.y_m});
  obs.av_lane = road.lane_at(obs.av_frenet.d_m);
  obs.target_lane = target_lane;
  obs.lane_change_requested = requested;
  obs.road = &road;
  obs.step_s = kDt;
  const double origin = obs.av_frenet.s_m;
  PredictionScene base;
  for (int i = 0; i < kHistoryPoints; ++i) {
    const int back = 2 * (kHistoryPoints - 1 - i);
    const int idx = static_cast<int>(av_history.size()) - 1 - back;
    RoadState st = av_history[static_cast<std::size_t>(std::max(idx, 0))];
    st.s_m -= origin;
    base.av_history[i] = st;
    base.av_history_valid[i] = idx >= 0;
  }
  for (const Hdv& h : hdvs) {
    sim::OtherVehicle o;
    o.id = h.id;
    o.frenet = {h.s_m + h.v_mps * t, h.d_m};
    o.x_m = o.frenet.s_m;
    o.y_m = h.d_m;
    o.speed_mps = h.v_mps;
    o.lane_index = road.lane_at(h.d_m);
    o.length_m = 4.5;
    o.width_m = 1.8;
    PredictionScene scene = base;
    for (int i = 0; i < kHistoryPoints; ++i) {
      const double ti = t - (kHistoryPoints - 1 - i) * kPredictorStep_s;
      scene.hdv_history[i] = {h.s_m + h.v_mps * ti - origin, h.d_m, h.v_mps, 0.0};
      scene.hdv_history_valid[i] = true;
    }
    scene.road = road.samples(std::min(origin, o.frenet.s_m) - kRoadBehind_m, origin, o.lane_index);
    obs.others.push_back(o);
    obs.other_scenes.push_back(scene);
  }
  obs.scene = obs.other_scenes.empty() ? base : obs.other_scenes.front();
  return obs;
}

struct Loop {
  RoadGeometry road = three_lane_road();
  vehicle::VehicleParams vehicle;
  vehicle::State av;
  std::deque<RoadState> history;
  double t = 0.0;
  int max_lane = 0;
  int failed_mpc_steps = 0;
  double min_d_m = 1e9;
  double max_d_m = -1e9;

  explicit Loop(double d_m, double v_mps) {
    av.x_m = 100.0;
    av.y_m = d_m;
    av.vx_mps = v_mps;
    history.push_back({av.x_m, av.y_m, v_mps, 0.0});
  }
  /// Runs the policy for `seconds`, requesting a change to `target_lane` from t = 0.
  void run(PipelinePolicy& policy, double seconds, int target_lane, const std::vector<Hdv>& hdvs) {
    for (int k = 0; k < static_cast<int>(std::lround(seconds / kDt)); ++k) {
      const sim::AvCommand cmd = policy.step(observe(road, av, t, history, hdvs, target_lane, true));
      failed_mpc_steps += cmd.diagnostics.mpc_fallback ? 1 : 0;
      av = vehicle::step_plant(av, cmd.input, kDt, vehicle);
      t += kDt;
      const double course = av.yaw_rad + std::atan2(av.vy_mps, av.vx_mps);
      const double v = std::hypot(av.vx_mps, av.vy_mps);
      history.push_back({av.x_m, av.y_m, v * std::cos(course), v * std::sin(course)});
      max_lane = std::max(max_lane, road.lane_at(av.y_m));
      min_d_m = std::min(min_d_m, av.y_m);
      max_d_m = std::max(max_d_m, av.y_m);
    }
  }
};

PipelinePolicy make_policy(const plan::PlannerConfig& planner, const control::MpcConfig& mpc,
                           std::shared_ptr<const HdvPredictor> interactive = nullptr) {
  auto cv = std::make_shared<plan::ConstantVelocityPredictor>(small_regions());
  return PipelinePolicy(PipelineConfig{}, planner, mpc, vehicle::VehicleParams{}, interactive ? interactive : cv, cv);
}

// The default: no wall clock decides (the real-time mode is forced where it is under test).
control::MpcConfig generous_mpc() { return control::MpcConfig{}; }

TEST(PipelinePolicy, ChangesLaneOnAnEmptyRoadWithinTheManoeuvreTime) {
  PipelinePolicy policy = make_policy(plan::PlannerConfig{}, generous_mpc());
  policy.reset();
  Loop loop(0.5 * kLane, 25.0);
  // Replanning every 0.2 s continues the manoeuvre rather than restarting it: done in about its 4.5 s.
  loop.run(policy, 5.0, 1, {});
  EXPECT_NEAR(loop.av.y_m, 1.5 * kLane, 0.2);
  loop.run(policy, 3.0, 1, {});
  EXPECT_NEAR(loop.av.y_m, 1.5 * kLane, 0.05);
  EXPECT_EQ(loop.max_lane, 1);                 // never beyond the target lane
  EXPECT_EQ(policy.statistics().replans, 40);  // every 0.2 s
  EXPECT_EQ(policy.statistics().mpc_fallbacks, 0);
  EXPECT_EQ(policy.statistics().planner_fallbacks, 0);
}

TEST(PipelinePolicy, UncertaintyWithoutCalibrationIsAConfigurationError) {
  auto bare = std::make_shared<plan::ConstantVelocityPredictor>();
  try {
    PipelinePolicy policy(PipelineConfig{}, plan::PlannerConfig{}, generous_mpc(), vehicle::VehicleParams{}, bare,
                          bare);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("planner.use_uncertainty"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("constant_velocity"), std::string::npos) << e.what();
  }
  plan::PlannerConfig off;
  off.use_uncertainty = false;
  EXPECT_NO_THROW(PipelinePolicy(PipelineConfig{}, off, generous_mpc(), vehicle::VehicleParams{}, bare, bare));
}

TEST(PipelinePolicy, NoFeasibleCandidateBrakesAndIsCounted) {
  // A slow HDV just ahead in the AV's lane and one alongside in the target lane: nothing is feasible.
  PipelinePolicy policy = make_policy(plan::PlannerConfig{}, generous_mpc());
  policy.reset();
  Loop loop(0.5 * kLane, 20.0);
  const std::vector<Hdv> hdvs = {{"ahead", 110.0, 0.5 * kLane, 10.0}, {"beside", 100.0, 1.5 * kLane, 20.0}};
  const sim::AvCommand first = policy.step(observe(loop.road, loop.av, 0.0, loop.history, hdvs, 1, true));
  EXPECT_TRUE(first.diagnostics.replanned);
  EXPECT_TRUE(first.diagnostics.planner_fallback);
  EXPECT_EQ(first.diagnostics.planner_status, "fallback_braking");
  EXPECT_EQ(first.diagnostics.feasible_candidates, 0);
  EXPECT_GT(first.diagnostics.rejections.safety_distance, 0);
  EXPECT_EQ(policy.statistics().planner_fallbacks, 1);
  loop.run(policy, 1.0, 1, hdvs);  // the MPC tracks the braking reference
  EXPECT_LT(loop.av.vx_mps, 18.0);
}

TEST(PipelinePolicy, BrakingWhileDriftingAcrossTheLaneStaysInTheLane) {
  // The closed-loop failure of docs/results.md (teacher, 110 km/h, episode 87): the AV has just entered the
  // right lane at 29 m/s, still moving right at 1.3 m/s, when nothing is feasible any more. The braking
  // reference must bring it back to the lane centre before it stops, not drift on while the speed falls.
  PipelinePolicy policy = make_policy(plan::PlannerConfig{}, generous_mpc());
  policy.reset();
  Loop loop(kLane - 0.3, 29.0);
  loop.av.yaw_rad = -0.045;
  loop.history.clear();
  for (int k = 40; k >= 0; --k) {  // the last 4 s of the same straight drift
    const double back = k * kDt;
    loop.history.push_back({loop.av.x_m - 29.0 * back, loop.av.y_m + 1.3 * back, 29.0, -1.3});
  }
  // Slow traffic ahead in both lanes, and a car alongside in the lane the AV is leaving.
  const std::vector<Hdv> hdvs = {
      {"ahead", 145.0, 0.5 * kLane, 12.0}, {"left", 95.0, 1.5 * kLane, 29.0}, {"left_ahead", 140.0, 1.5 * kLane, 12.0}};
  loop.run(policy, 8.0, 0, hdvs);
  EXPECT_GT(policy.statistics().planner_fallbacks, 10);  // it did brake for most of the time
  EXPECT_LT(loop.av.vx_mps, 15.0);
  EXPECT_GT(loop.min_d_m, 0.5 * kLane - 0.6) << "drifted towards the road edge";
  EXPECT_LT(loop.max_d_m, kLane);
  EXPECT_NEAR(loop.av.y_m, 0.5 * kLane, 0.3);
}

TEST(PipelinePolicy, MpcDeadlineFallsBackAndIsCounted) {
  control::MpcConfig zero = generous_mpc();
  zero.solver = control::MpcSolver::kIpopt;
  zero.real_time = true;
  zero.deadline_s = 0.0;  // real-time mode: every solve misses its deadline
  PipelinePolicy policy = make_policy(plan::PlannerConfig{}, zero);
  policy.reset();
  Loop loop(0.5 * kLane, 20.0);
  loop.run(policy, 0.5, 1, {});
  EXPECT_EQ(policy.statistics().mpc_fallbacks, 5);
  EXPECT_EQ(loop.failed_mpc_steps, 5);
  EXPECT_LT(loop.av.vx_mps, 20.0);  // the braking fallback (no previous solution to shift)
}

// Computation delay in simulated time: with plan_latency_steps = 2 a planning cycle's reference takes effect
// two steps after the observation it came from; the first plan of an episode at once. The same episode
// without latency uses each plan at once.
TEST(PipelinePolicy, PlanLatencyDelaysEachPlanByItsSteps) {
  PipelineConfig late;
  late.plan_latency_steps = 2;
  auto cv = std::make_shared<plan::ConstantVelocityPredictor>(small_regions());
  PipelinePolicy delayed(late, plan::PlannerConfig{}, generous_mpc(), vehicle::VehicleParams{}, cv, cv);
  PipelinePolicy direct = make_policy(plan::PlannerConfig{}, generous_mpc());
  delayed.reset();
  direct.reset();
  Loop a(0.5 * kLane, 25.0);
  Loop b(0.5 * kLane, 25.0);
  std::vector<double> first_x;  // the active plan's first reference point at every step
  std::vector<double> first_x_direct;
  for (int k = 0; k < 8; ++k) {
    a.run(delayed, kDt, 1, {});
    b.run(direct, kDt, 1, {});
    first_x.push_back(delayed.last_plan().reference.front().x_m);
    first_x_direct.push_back(direct.last_plan().reference.front().x_m);
  }
  // Steps 0–7 at t = 0 … 0.7 s; replans at 0, 0.2, 0.4, 0.6 s.
  EXPECT_EQ(first_x[0], first_x[1]);  // the first plan, at once
  EXPECT_EQ(first_x[2], first_x[3]);  // the 0.2 s plan waits until 0.4 s ...
  EXPECT_EQ(first_x[2], first_x[0]);
  EXPECT_NE(first_x[4], first_x[3]);                // ... and then takes over
  EXPECT_NE(first_x_direct[2], first_x_direct[1]);  // without latency at once
  EXPECT_EQ(delayed.statistics().replans, 4);
  EXPECT_EQ(delayed.statistics().mpc_fallbacks, 0);
}

/// Fails (NaN) for every scene, as a broken model would.
class NonFinitePredictor final : public HdvPredictor {
 public:
  PredictionResult predict(const PredictionScene&, const std::vector<PlanPath>&) const override {
    PredictionResult r;
    r.status = PredictionStatus::kNonFinite;
    r.message = "network output contains NaN or Inf";
    return r;
  }
  std::string name() const override { return "broken_model"; }
  bool has_uncertainty() const override { return true; }
};

TEST(PipelinePolicy, NonFinitePredictionFallsBackToConstantVelocityForThatVehicle) {
  PipelinePolicy policy = make_policy(plan::PlannerConfig{}, generous_mpc(), std::make_shared<NonFinitePredictor>());
  policy.reset();
  Loop loop(0.5 * kLane, 25.0);
  const std::vector<Hdv> hdvs = {{"near", 60.0, 1.5 * kLane, 25.0}, {"far", 400.0, 0.5 * kLane, 25.0}};
  const sim::AvCommand cmd = policy.step(observe(loop.road, loop.av, 0.0, loop.history, hdvs, 1, true));
  EXPECT_EQ(cmd.diagnostics.prediction_fallbacks, 1);                // "near" is interactive; "far" is beyond the range
  EXPECT_EQ(cmd.diagnostics.planner_status, "prediction_fallback");  // a plan, but not a plain "ok"
  EXPECT_FALSE(cmd.diagnostics.planner_fallback);                    // not braking either
  EXPECT_EQ(cmd.diagnostics.hdvs_beyond_perception, 1);              // "far" (400 m) is counted, not planned
  EXPECT_EQ(cmd.diagnostics.mpc_unchecked_constraints, 0);
  ASSERT_EQ(cmd.diagnostics.predictions.size(), 1U);
  EXPECT_EQ(cmd.diagnostics.predictions[0].hdv_id, "near");
  EXPECT_EQ(cmd.diagnostics.predictions[0].predictor, "constant_velocity");
  EXPECT_EQ(cmd.diagnostics.predictions[0].regions.size(), static_cast<std::size_t>(kHorizonPoints));
  EXPECT_EQ(policy.statistics().prediction_fallbacks, 1);
}

// log_predictions: "nearest" logs the nearest HDV's prediction for the chosen plan, "interactive" every HDV
// within the interaction range (not the ones the constant-velocity fallback covers beyond it), in the order
// of the observation.
TEST(PipelinePolicy, LogsTheNearestOrEveryInteractiveHdvsPrediction) {
  // The AV is at s = 100 m: 45 m ahead, 8 m behind (nearest), 120 m ahead (beyond the 60 m interaction range).
  const std::vector<Hdv> hdvs = {
      {"ahead", 145.0, 1.5 * kLane, 25.0}, {"beside", 92.0, 1.5 * kLane, 25.0}, {"far", 220.0, 0.5 * kLane, 25.0}};
  for (const std::string mode : {"nearest", "interactive"}) {
    SCOPED_TRACE(mode);
    PipelineConfig config;
    config.log_predictions = mode;
    auto cv = std::make_shared<plan::ConstantVelocityPredictor>(small_regions());
    PipelinePolicy policy(config, plan::PlannerConfig{}, generous_mpc(), vehicle::VehicleParams{}, cv, cv);
    policy.reset();
    Loop loop(0.5 * kLane, 25.0);
    const sim::AvCommand cmd = policy.step(observe(loop.road, loop.av, 0.0, loop.history, hdvs, 1, true));
    std::vector<std::string> ids;
    for (const PredictionRecord& p : cmd.diagnostics.predictions) {
      ids.push_back(p.hdv_id);
      EXPECT_EQ(p.regions.size(), static_cast<std::size_t>(kHorizonPoints));
    }
    if (mode == "nearest") {
      EXPECT_EQ(ids, std::vector<std::string>({"beside"}));
    } else {
      EXPECT_EQ(ids, std::vector<std::string>({"ahead", "beside"}));
    }
  }
}

}  // namespace
}  // namespace iaplan::pipeline
