#include "iaplan/plan/constant_velocity_predictor.hpp"
#include "plan/braking.hpp"
#include "iaplan/plan/planner.hpp"
#include "iaplan/uq/calibration.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/config/reader.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace iaplan::plan {
namespace {

constexpr double kLane = 3.5;

PredictionScene scene_with_hdv(double s, double d, double vs, double vd = 0.0) {
  PredictionScene scene;
  for (int i = 0; i < kHistoryPoints; ++i) {
    const double t = (i - (kHistoryPoints - 1)) * kPredictorStep_s;
    scene.hdv_history[i] = {s + vs * t, d + vd * t, vs, vd};
    scene.hdv_history_valid[i] = true;
    scene.av_history_valid[i] = true;
  }
  return scene;
}

// AV at 20 m/s in the centre of lane 0 (d = 1.75), may change to lane 1 (d = 5.25).
PlannerInput base_input(double speed = 20.0) {
  PlannerInput in;
  in.av = {0.0, 0.5 * kLane, speed, 0.0};
  in.current_lane_centre_d_m = 0.5 * kLane;
  in.target_lane_centres_d_m = {1.5 * kLane};
  in.speed_limit_mps = 33.0;
  in.origin_arc_length_m = 100.0;
  return in;
}

int count_kind(const PlannerResult& r, CandidateKind kind) {
  int n = 0;
  for (const Candidate& c : r.candidates) {
    n += c.kind == kind;
  }
  return n;
}

// The tests with the bare constant-velocity predictor (no error regions) plan without the uncertainty
// constraint; with it, such a predictor is a configuration error (tested below).
PlannerConfig no_uncertainty() {
  PlannerConfig cfg;
  cfg.use_uncertainty = false;
  return cfg;
}

// The paper's single braking per lane, without the quick returns (they have their own test below): the
// braking tests that pick candidates by their place in the set.
PlannerConfig regular_braking(PlannerConfig cfg) {
  cfg.braking_quick_lateral_share = 0.0;
  return cfg;
}

const ReferenceLine& straight() {
  static const ReferenceLine line = ReferenceLine::straight({0.0, 0.0}, 0.0, 2000.0);
  return line;
}

TEST(Planner, GeneratesTheCandidateGrid) {
  const PlannerConfig cfg = no_uncertainty();  // 5 speeds, delays {0, 1}, one lateral time
  const ConstantVelocityPredictor cv;
  const PlannerResult r = plan_cycle(base_input(), cv, straight(), cfg, vehicle::VehicleParams{});
  EXPECT_EQ(count_kind(r, CandidateKind::kLaneKeep), 5);
  EXPECT_EQ(count_kind(r, CandidateKind::kLaneChange), 10);
  // Braking in the current lane, into the target lane, and into it as a quick return (none for the current
  // lane: at rest on its centre, the quick return would be the same path).
  EXPECT_EQ(count_kind(r, CandidateKind::kBraking), 3);
  EXPECT_EQ(r.candidates[15].kind, CandidateKind::kBraking);
  EXPECT_DOUBLE_EQ(r.candidates[15].target_d_m, 0.5 * kLane);
  EXPECT_DOUBLE_EQ(r.candidates[16].target_d_m, 1.5 * kLane);
  EXPECT_DOUBLE_EQ(r.candidates[17].target_d_m, 1.5 * kLane);
  EXPECT_DOUBLE_EQ(r.candidates[17].lateral_time_s,
                   std::max(cfg.braking_quick_min_lateral_s, 0.5 * r.candidates[16].lateral_time_s));
  EXPECT_LT(r.candidates[17].lateral_time_s, r.candidates[16].lateral_time_s);
  EXPECT_EQ(r.status, PlannerStatus::kOk);
  EXPECT_EQ(r.feasible_count, 15);
  // MPC reference: 0 … 5 s at 0.1 s, starting at the AV (world x = 100 on the straight line).
  ASSERT_EQ(r.reference.size(), 51u);
  EXPECT_NEAR(r.reference[0].x_m, 100.0, 1e-9);
  EXPECT_NEAR(r.reference[0].y_m, 1.75, 1e-9);
  EXPECT_NEAR(r.reference[0].speed_mps, 20.0, 1e-9);
  // 5 Hz plan path: every second reference sample.
  const Candidate& chosen = r.candidates[r.chosen];
  EXPECT_NEAR(chosen.path[0].s_m + 100.0, r.reference[2].x_m, 1e-9);
  EXPECT_NEAR(chosen.path[24].d_m, r.reference[50].y_m, 1e-9);
}

TEST(Planner, NoHdvPrefersLaneKeepingAtConstantSpeed) {
  // Without traffic the safety indicator is zero for all; keeping the lane at the current speed has zero
  // side slip and heading change, so in one ranking over all candidates with the paper's three criteria it is
  // the ideal point.
  PlannerConfig cfg = no_uncertainty();
  cfg.lane_change_priority = false;
  cfg.weight_efficiency = 0.0;
  const ConstantVelocityPredictor cv;
  const PlannerResult r = plan_cycle(base_input(), cv, straight(), cfg, vehicle::VehicleParams{});
  const Candidate& c = r.candidates[r.chosen];
  EXPECT_EQ(c.kind, CandidateKind::kLaneKeep);
  EXPECT_NEAR(c.target_speed_mps, 20.0, 1e-12);
  EXPECT_NEAR(c.closeness, 1.0, 1e-12);
  // With lane-change priority (the default) the feasible lane changes are ranked among themselves.
  const PlannerResult goal = plan_cycle(base_input(), cv, straight(), no_uncertainty(), vehicle::VehicleParams{});
  EXPECT_EQ(goal.candidates[goal.chosen].kind, CandidateKind::kLaneChange);
  // With our optional efficiency criterion the AV speeds up towards the desired speed.
  PlannerConfig eff = cfg;
  eff.weight_efficiency = 0.5;
  PlannerInput in = base_input();
  in.desired_speed_mps = 30.0;
  const PlannerResult fast = plan_cycle(in, cv, straight(), eff, vehicle::VehicleParams{});
  EXPECT_EQ(fast.candidates[fast.chosen].kind, CandidateKind::kLaneKeep);
  EXPECT_NEAR(fast.candidates[fast.chosen].target_speed_mps, 24.0, 1e-12);
}

TEST(Planner, SlowLeaderMakesLaneChangeTheChoice) {
  PlannerInput in = base_input();
  in.hdvs.push_back({scene_with_hdv(30.0, 0.5 * kLane, 12.0)});  // slow car ahead in the AV's lane
  PlannerConfig cfg;
  cfg.use_uncertainty = false;
  const ConstantVelocityPredictor cv;
  const PlannerResult r = plan_cycle(in, cv, straight(), cfg, vehicle::VehicleParams{});
  EXPECT_EQ(r.status, PlannerStatus::kOk);
  EXPECT_EQ(r.candidates[r.chosen].kind, CandidateKind::kLaneChange);
  EXPECT_GT(r.rejection_counts[static_cast<int>(RejectionReason::kSafetyDistance)], 0);
  EXPECT_GT(r.reference.back().y_m, 5.0);
}

TEST(Planner, NegligibleRiskDoesNotDominateRanking) {
  // A far HDV ahead in the AV's lane (100 m, same speed): O_saf is ~1e-30 for every candidate. Without the
  // floor, vector normalisation turns these into full-range differences and the safety weight picks the
  // slowest candidate; with it, the efficiency criterion decides.
  PlannerInput in = base_input();
  in.target_lane_centres_d_m.clear();
  in.desired_speed_mps = 30.0;
  in.hdvs.push_back({scene_with_hdv(100.0, 0.5 * kLane, 20.0)});
  PlannerConfig cfg;
  cfg.use_uncertainty = false;
  cfg.weight_efficiency = 0.5;
  const ConstantVelocityPredictor cv;
  const PlannerResult floored = plan_cycle(in, cv, straight(), cfg, vehicle::VehicleParams{});
  EXPECT_LT(floored.candidates[floored.chosen].indicators.safety, 1e-20);
  EXPECT_NEAR(floored.candidates[floored.chosen].target_speed_mps, 24.0, 1e-12);
  cfg.safety_negligible = 0.0;  // the paper's TOPSIS
  const PlannerResult paper = plan_cycle(in, cv, straight(), cfg, vehicle::VehicleParams{});
  EXPECT_LT(paper.candidates[paper.chosen].target_speed_mps, 24.0);
}

TEST(Planner, AggressiveCandidateRejectedForSideSlip) {
  PlannerConfig cfg = no_uncertainty();
  cfg.lane_change_times_s = {1.0};  // 3.5 m in 1 s at 10 m/s: path curvature ≈ 0.2 1/m
  cfg.start_delays_s = {0.0};
  cfg.target_speed_offsets_mps = {0.0};
  const ConstantVelocityPredictor cv;
  const PlannerResult r = plan_cycle(base_input(10.0), cv, straight(), cfg, vehicle::VehicleParams{});
  ASSERT_EQ(r.candidates.size(), 4u);  // keep, change, brake in the lane, brake into the target lane
  EXPECT_EQ(r.candidates[1].kind, CandidateKind::kLaneChange);
  EXPECT_EQ(r.candidates[1].rejection, RejectionReason::kSideSlip);
  EXPECT_GT(r.candidates[1].max_abs_side_slip_rad, std::atan(0.02 * 0.85 * 9.81));
  EXPECT_TRUE(r.candidates[0].feasible());
  EXPECT_EQ(r.chosen, 0);
  // The lane change, and braking into the target lane in the 1 s the manoeuvre grid gives it.
  EXPECT_EQ(r.rejection_counts[static_cast<int>(RejectionReason::kSideSlip)], 2);
  EXPECT_EQ(r.candidates[3].rejection, RejectionReason::kSideSlip);
  // The standard 4.5 s lane change at the same speed is well inside the limit.
  cfg.lane_change_times_s = {4.5};
  const PlannerResult ok = plan_cycle(base_input(10.0), cv, straight(), cfg, vehicle::VehicleParams{});
  EXPECT_TRUE(ok.candidates[1].feasible());
}

TEST(Planner, ErrorEllipseRejectsCandidateOnlyWithUncertainty) {
  // HDV in the target lane 12 m ahead at the AV's speed: the lane change ends 12 m behind it (7.5 m between
  // the boxes). A longitudinal error σ = 3 m gives a 7.3 m semi-axis: 7.5 < 7.3 + S_saf.
  PlannerInput in = base_input();
  in.hdvs.push_back({scene_with_hdv(12.0, 1.5 * kLane, 20.0)});
  PlannerConfig cfg;
  cfg.target_speed_offsets_mps = {0.0};
  cfg.start_delays_s = {0.0};
  const ConstantVelocityPredictor uncertain(
      uq::gaussian_regions(std::vector<Covariance2>(kHorizonPoints, Covariance2{9.0, 0.0, 0.04}), 0.95));
  cfg.use_uncertainty = false;
  const PlannerResult without = plan_cycle(in, uncertain, straight(), cfg, vehicle::VehicleParams{});
  ASSERT_EQ(without.candidates[1].kind, CandidateKind::kLaneChange);
  EXPECT_TRUE(without.candidates[1].feasible()) << without.candidates[1].min_distance_margin_m;
  cfg.use_uncertainty = true;
  const PlannerResult with = plan_cycle(in, uncertain, straight(), cfg, vehicle::VehicleParams{});
  EXPECT_EQ(with.candidates[1].rejection, RejectionReason::kSafetyDistance);
  EXPECT_TRUE(with.candidates[0].feasible());
  EXPECT_EQ(with.chosen, 0);
  // The ellipse also raises the safety cost of the candidates that stay feasible.
  EXPECT_GT(with.candidates[0].indicators.safety, without.candidates[0].indicators.safety);
}

// Regions per speed class: the same HDV 12 m ahead is a conflict for the lane change when its class's
// longitudinal σ is 3 m (the fast road's class) and none when it is 0.3 m (the slow road's); the predictor picks
// the class by the speed limit of the HDV's lane where it is (the road sample nearest it).
PredictionScene on_road(PredictionScene scene, double speed_limit_mps) {
  for (int k = 0; k < kRoadPoints; ++k) {
    scene.road[k].s_m = -30.0 + kRoadSpacing_m * k;
    scene.road[k].speed_limit_mps = k == 4 ? speed_limit_mps : 99.0;  // s = 10 m, the sample nearest s = 12 m
    scene.road[k].valid = true;
  }
  return scene;
}

TEST(Planner, SpeedClassRegionsFollowTheHdvsRoad) {
  ErrorRegions regions;
  regions.pooled = uq::gaussian_regions(std::vector<Covariance2>(kHorizonPoints, Covariance2{1.0, 0.0, 0.04}), 0.95);
  regions.speed_limit_edges_mps = {25.0, 50.0};
  regions.classes = {uq::gaussian_regions(std::vector<Covariance2>(kHorizonPoints, Covariance2{0.09, 0.0, 0.04}), 0.95),
                     uq::gaussian_regions(std::vector<Covariance2>(kHorizonPoints, Covariance2{9.0, 0.0, 0.04}), 0.95),
                     uq::gaussian_regions(std::vector<Covariance2>(kHorizonPoints, Covariance2{4.0, 0.0, 0.04}), 0.95)};
  const ConstantVelocityPredictor cv(regions);
  const PlanPath plan{};
  const auto ss = [&](const PredictionScene& scene) {
    return cv.predict(scene, {plan}).step_uncertainty[3].covariance.ss;
  };
  EXPECT_DOUBLE_EQ(ss(on_road(scene_with_hdv(12.0, 1.5 * kLane, 20.0), 30.6)), 9.0);
  EXPECT_DOUBLE_EQ(ss(on_road(scene_with_hdv(12.0, 1.5 * kLane, 20.0), 16.7)), 0.09);
  EXPECT_DOUBLE_EQ(ss(scene_with_hdv(12.0, 1.5 * kLane, 20.0)), 1.0);  // no road sample: the pooled regions

  PlannerConfig cfg;
  cfg.target_speed_offsets_mps = {0.0};
  cfg.start_delays_s = {0.0};
  PlannerInput fast = base_input();
  fast.hdvs.push_back({on_road(scene_with_hdv(12.0, 1.5 * kLane, 20.0), 30.6)});
  EXPECT_EQ(plan_cycle(fast, cv, straight(), cfg, vehicle::VehicleParams{}).candidates[1].rejection,
            RejectionReason::kSafetyDistance);
  PlannerInput slow = base_input();
  slow.hdvs.push_back({on_road(scene_with_hdv(12.0, 1.5 * kLane, 20.0), 16.7)});
  EXPECT_TRUE(plan_cycle(slow, cv, straight(), cfg, vehicle::VehicleParams{}).candidates[1].feasible());
}

TEST(Planner, MirroredScenarioGivesMirroredChoice) {
  PlannerInput left = base_input();
  left.hdvs.push_back({scene_with_hdv(30.0, 0.5 * kLane, 12.0)});
  left.hdvs.push_back({scene_with_hdv(-25.0, 1.5 * kLane, 24.0, 0.1)});
  PlannerInput right = left;
  right.av.d_m = -left.av.d_m;
  right.current_lane_centre_d_m = -left.current_lane_centre_d_m;
  right.target_lane_centres_d_m = {-left.target_lane_centres_d_m[0]};
  right.hdvs[0].scene = scene_with_hdv(30.0, -0.5 * kLane, 12.0);
  right.hdvs[1].scene = scene_with_hdv(-25.0, -1.5 * kLane, 24.0, -0.1);
  const PlannerConfig cfg = no_uncertainty();
  const ConstantVelocityPredictor cv;
  const PlannerResult a = plan_cycle(left, cv, straight(), cfg, vehicle::VehicleParams{});
  const PlannerResult b = plan_cycle(right, cv, straight(), cfg, vehicle::VehicleParams{});
  ASSERT_EQ(a.candidates.size(), b.candidates.size());
  EXPECT_EQ(a.chosen, b.chosen);
  for (std::size_t i = 0; i < a.candidates.size(); ++i) {
    EXPECT_EQ(a.candidates[i].rejection, b.candidates[i].rejection);
    EXPECT_NEAR(a.candidates[i].closeness, b.candidates[i].closeness, 1e-9);
  }
  for (std::size_t i = 0; i < a.reference.size(); ++i) {
    EXPECT_NEAR(a.reference[i].y_m, -b.reference[i].y_m, 1e-9);
    EXPECT_NEAR(a.reference[i].heading_rad, -b.reference[i].heading_rad, 1e-9);
  }
}

TEST(Planner, BrakingFallbackWhenNothingIsFeasible) {
  // A slow car just ahead in the AV's lane and another alongside in the target lane.
  PlannerInput in = base_input();
  in.hdvs.push_back({scene_with_hdv(8.0, 0.5 * kLane, 10.0)});
  in.hdvs.push_back({scene_with_hdv(0.0, 1.5 * kLane, 20.0)});
  const PlannerConfig cfg = no_uncertainty();
  const ConstantVelocityPredictor cv;
  const PlannerResult r = plan_cycle(in, cv, straight(), cfg, vehicle::VehicleParams{});
  EXPECT_EQ(r.status, PlannerStatus::kFallbackBraking);
  EXPECT_EQ(r.feasible_count, 0);
  EXPECT_EQ(r.candidates[r.chosen].kind, CandidateKind::kBraking);
  EXPECT_LT(r.reference.back().speed_mps, r.reference.front().speed_mps);
  int total = 0;
  for (int n : r.rejection_counts) {
    total += n;
  }
  EXPECT_EQ(total, static_cast<int>(r.candidates.size()));
}

TEST(Planner, BrakingReachesTheLaneCentreBeforeTheStandstill) {
  // Off-centre and moving sideways at 10 m/s: the braking reference settles laterally while the AV still
  // moves forward (a car cannot move sideways at a standstill), and then stays put.
  PlannerInput in = base_input(10.0);
  in.av.d_m = 0.5 * kLane + 0.8;
  in.av.vd_mps = 0.6;  // still moving away from the centre
  const PlannerConfig cfg = regular_braking(no_uncertainty());
  const ConstantVelocityPredictor cv;
  const PlannerResult r = plan_cycle(in, cv, straight(), cfg, vehicle::VehicleParams{});
  const Candidate& brake = r.candidates[r.candidates.size() - 2];  // the current lane's
  ASSERT_EQ(brake.kind, CandidateKind::kBraking);
  ASSERT_DOUBLE_EQ(brake.target_d_m, 0.5 * kLane);
  // Stop from 10 m/s at the braking deceleration with the jerk ramp; the lateral motion takes 0.7 of it.
  const double stop_s = SpeedProfile(10.0, 0.0, 0.0, cfg.braking_decel_mps2, cfg.braking_jerk_mps3).settle_time_s();
  EXPECT_NEAR(brake.lateral_time_s, 0.7 * stop_s, 1e-9);
  EXPECT_LT(brake.lateral_time_s, cfg.lane_change_times_s.front());
  for (int k = 0; k < kHorizonPoints; ++k) {
    const double t = (k + 1) * kPredictorStep_s;
    if (t >= brake.lateral_time_s) {
      EXPECT_NEAR(brake.path[k].d_m, 0.5 * kLane, 1e-9) << "t = " << t;
    }
  }
  // At 40 m/s the stop takes longer than the configured lateral time, which is kept.
  PlannerInput fast = base_input(40.0);
  fast.av.d_m = 0.5 * kLane + 0.8;
  const PlannerResult rf = plan_cycle(fast, cv, straight(), cfg, vehicle::VehicleParams{});
  EXPECT_DOUBLE_EQ(rf.candidates[rf.candidates.size() - 2].lateral_time_s, cfg.lane_change_times_s.front());
}

TEST(Planner, BrakingFallbackBrakesInTheLaneWithMoreRoom) {
  // Nothing is feasible: a fast car closes in from behind in the AV's lane and slower cars are ahead in both
  // lanes. Braking in the own lane leaves the AV in the fast car's way; braking into the target lane does not.
  PlannerInput in = base_input(30.0);
  in.hdvs.push_back({scene_with_hdv(-60.0, 0.5 * kLane, 42.0)});
  in.hdvs.push_back({scene_with_hdv(50.0, 0.5 * kLane, 22.0)});
  in.hdvs.push_back({scene_with_hdv(55.0, 1.5 * kLane, 15.0)});
  const PlannerConfig cfg = regular_braking(no_uncertainty());
  const ConstantVelocityPredictor cv;
  const PlannerResult r = plan_cycle(in, cv, straight(), cfg, vehicle::VehicleParams{});
  ASSERT_EQ(r.status, PlannerStatus::kFallbackBraking) << r.message;
  const std::size_t own = r.candidates.size() - 2;
  const std::size_t into = r.candidates.size() - 1;
  ASSERT_EQ(r.candidates[own].kind, CandidateKind::kBraking);
  ASSERT_EQ(r.candidates[into].kind, CandidateKind::kBraking);
  EXPECT_LT(r.candidates[own].min_distance_margin_m, 0.0);
  EXPECT_GT(r.candidates[into].min_distance_margin_m, r.candidates[own].min_distance_margin_m + 1.0);
  EXPECT_EQ(r.chosen, static_cast<int>(into));
  // The same when the other lane is not a target but an escape lane (e.g. the lane the AV is leaving); an
  // escape lane equal to the current one adds nothing.
  PlannerInput escape = in;
  escape.target_lane_centres_d_m.clear();
  escape.escape_lane_centres_d_m = {0.5 * kLane, 1.5 * kLane};
  const PlannerResult e = plan_cycle(escape, cv, straight(), cfg, vehicle::VehicleParams{});
  ASSERT_EQ(e.status, PlannerStatus::kFallbackBraking) << e.message;
  EXPECT_EQ(count_kind(e, CandidateKind::kBraking), 2);
  EXPECT_EQ(e.candidates[e.chosen].kind, CandidateKind::kBraking);
  EXPECT_DOUBLE_EQ(e.candidates[e.chosen].target_d_m, 1.5 * kLane);
  // At 20 m/s the stop (5.3 s at 4 m/s^2) leaves 3.7 s for the lateral motion, which would need more than
  // 0.1 rad against the road as the speed falls: a swerve, not an escape. The AV brakes in its lane.
  PlannerInput slow = base_input(20.0);
  slow.hdvs.push_back({scene_with_hdv(-50.0, 0.5 * kLane, 30.0)});
  slow.hdvs.push_back({scene_with_hdv(40.0, 0.5 * kLane, 14.0)});
  slow.hdvs.push_back({scene_with_hdv(40.0, 1.5 * kLane, 10.0)});
  const PlannerResult sr = plan_cycle(slow, cv, straight(), cfg, vehicle::VehicleParams{});
  ASSERT_EQ(sr.status, PlannerStatus::kFallbackBraking) << sr.message;
  const Candidate& slow_into = sr.candidates.back();
  ASSERT_DOUBLE_EQ(slow_into.target_d_m, 1.5 * kLane);
  EXPECT_GT(slow_into.min_distance_margin_m, sr.candidates[sr.candidates.size() - 2].min_distance_margin_m + 1.0);
  EXPECT_EQ(sr.chosen, static_cast<int>(sr.candidates.size()) - 2);
}

TEST(Planner, BrakingFallbackKeepsTheManoeuvreInProgressUnlessAnotherLaneHasMuchMoreRoom) {
  // Nothing is feasible (slow cars 40 m ahead in both lanes at 30 m/s), and hard braking clears both.
  PlannerConfig cfg = regular_braking(no_uncertainty());
  cfg.braking_decel_mps2 = 8.0;
  PlannerInput in = base_input(30.0);
  in.av.d_m = 0.5 * kLane + 0.5;
  in.hdvs.push_back({scene_with_hdv(40.0, 0.5 * kLane, 15.0)});
  in.hdvs.push_back({scene_with_hdv(40.0, 1.5 * kLane, 15.0)});
  const ConstantVelocityPredictor cv;
  const int own = 15;
  const int into = 16;
  PlannerResult r = plan_cycle(in, cv, straight(), cfg, vehicle::VehicleParams{});
  ASSERT_EQ(r.status, PlannerStatus::kFallbackBraking) << r.message;
  ASSERT_EQ(static_cast<int>(r.candidates.size()), into + 1);
  ASSERT_NEAR(r.candidates[own].min_distance_margin_m, r.candidates[into].min_distance_margin_m, 1.0);
  EXPECT_EQ(r.chosen, own);  // no manoeuvre in progress: the current lane
  // The same room in both lanes, a lane change into the target lane in progress: it continues.
  in.manoeuvre_target_d_m = 1.5 * kLane;
  in.manoeuvre_time_s = 4.0;
  r = plan_cycle(in, cv, straight(), cfg, vehicle::VehicleParams{});
  ASSERT_EQ(r.status, PlannerStatus::kFallbackBraking) << r.message;
  EXPECT_EQ(r.chosen, into);
  // A car much closer in the target lane: the current lane has more than 1 m more room and wins.
  in.hdvs[1] = {scene_with_hdv(22.0, 1.5 * kLane, 15.0)};
  r = plan_cycle(in, cv, straight(), cfg, vehicle::VehicleParams{});
  ASSERT_EQ(r.status, PlannerStatus::kFallbackBraking) << r.message;
  EXPECT_GT(r.candidates[own].min_distance_margin_m, r.candidates[into].min_distance_margin_m + 1.0);
  EXPECT_EQ(r.chosen, own);
}

namespace {

// At 5 m/s, 0.3 m off its lane's centre, a lane change into lane 1 in progress, cars almost standing 7 m ahead in
// both lanes: nothing is feasible, and braking into lane 1 is a swerve (with hard braking, 8 m/s^2).
PlannerConfig swerve_config() {
  PlannerConfig cfg = no_uncertainty();
  cfg.braking_decel_mps2 = 8.0;
  return cfg;
}

PlannerInput swerve_input() {
  PlannerInput in = base_input(5.0);
  in.av.d_m = 0.5 * kLane + 0.3;
  in.hdvs.push_back({scene_with_hdv(7.0, 0.5 * kLane, 1.0)});
  in.hdvs.push_back({scene_with_hdv(7.0, 1.5 * kLane, 1.0)});
  in.manoeuvre_target_d_m = 1.5 * kLane;
  in.manoeuvre_time_s = 4.0;
  return in;
}

// Lanes 0 and 1 on a straight 2 km road (sections added by the test).
RoadGeometry two_lane_road() {
  RoadGeometry road;
  road.reference = ReferenceLine::straight({0.0, 0.0}, 0.0, 2000.0);
  road.lanes = {{0, kLane, 0.5 * kLane, 30.0}, {1, kLane, 1.5 * kLane, 30.0}};
  return road;
}

}  // namespace

TEST(Planner, BrakingFallbackDoesNotFinishAManoeuvreAsASwerve) {
  // At 5 m/s the braking into the manoeuvre's lane must cover 3 m sideways within the stop (about 1 s): far
  // over the escape heading limit. The kept manoeuvre gets no exemption: the AV brakes in its own lane (merge
  // episodes at 60 km/h, where the exemption left the AV stopped askew, docs/results.md).
  const PlannerConfig cfg = swerve_config();
  const PlannerInput in = swerve_input();
  const ConstantVelocityPredictor cv;
  const PlannerResult r = plan_cycle(in, cv, straight(), cfg, vehicle::VehicleParams{});
  ASSERT_EQ(r.status, PlannerStatus::kFallbackBraking) << r.message;
  ASSERT_GE(r.chosen, 0);
  const Candidate& chosen = r.candidates[static_cast<std::size_t>(r.chosen)];
  EXPECT_EQ(chosen.kind, CandidateKind::kBraking);
  EXPECT_NEAR(chosen.target_d_m, in.current_lane_centre_d_m, 1e-9) << "braked into the manoeuvre's lane";
  for (const Candidate& c : r.candidates) {
    if (c.kind == CandidateKind::kBraking && std::abs(c.target_d_m - 1.5 * kLane) < 1e-9) {
      double worst = 0.0;
      for (double yaw : c.path_yaw_rad) worst = std::max(worst, std::abs(yaw));
      EXPECT_GT(worst, cfg.braking_max_escape_heading_rad);  // the swerve it avoided
    }
  }
}

TEST(Planner, BrakingFallbackSwervesRatherThanLeaveTheRoad) {
  // The swerve of the test above, but the AV's own lane ends just ahead: braking in it stops with the front
  // past the end (off the road), so the AV brakes into the manoeuvre's lane in spite of the heading (merge
  // episode 587, docs/results.md: it stopped in the ending lane's taper).
  const PlannerConfig cfg = swerve_config();
  PlannerInput in = swerve_input();
  RoadGeometry road = two_lane_road();
  in.road = &road;
  const ConstantVelocityPredictor cv;
  const vehicle::VehicleParams veh;
  const PlannerResult open = plan_cycle(in, cv, straight(), cfg, veh);
  ASSERT_DOUBLE_EQ(open.candidates[static_cast<std::size_t>(open.chosen)].target_d_m, 0.5 * kLane);  // the case above
  // Lane 0 ends 0.5 m short of where the AV's front stops.
  const double stop_s = in.origin_arc_length_m + open.candidates[static_cast<std::size_t>(open.chosen)].path.back().s_m;
  road.sections = {{stop_s + 0.5 * veh.length_m - 0.5, {{0, kLane, 1.5 * kLane, 30.0}}}};
  const PlannerResult r = plan_cycle(in, cv, straight(), cfg, veh);
  ASSERT_EQ(r.status, PlannerStatus::kFallbackBraking) << r.message;
  ASSERT_GE(r.chosen, 0);
  const Candidate& chosen = r.candidates[static_cast<std::size_t>(r.chosen)];
  EXPECT_EQ(chosen.kind, CandidateKind::kBraking);
  EXPECT_NEAR(chosen.target_d_m, 1.5 * kLane, 1e-9);
  EXPECT_FALSE(chosen.leaves_road);
  for (const Candidate& c : r.candidates) {
    if (c.kind == CandidateKind::kBraking && std::abs(c.target_d_m - 0.5 * kLane) < 1e-9) {
      EXPECT_TRUE(c.leaves_road);  // what it avoided (its rejection names the side slip, checked first)
    }
  }
}

TEST(Planner, BrakingIntoALaneThatTapersAwayIsOffTheRoad) {
  // Merge episode 995 (docs/results.md): aborting a lane change at 25 m/s, the AV (just across the line into
  // lane 1) brakes back into its ending lane 0. The stop lies inside the junction where lane 0 tapers away:
  // with the lane's layout running on to the next section the braking looked on the road, and the AV stopped
  // off it. Along the taper it is off the road, and the AV brakes in lane 1 behind the slow car instead.
  PlannerInput in = base_input(25.0);
  in.av.d_m = 3.7;
  in.av.vd_mps = -0.3;
  in.current_lane_centre_d_m = 1.5 * kLane;
  in.target_lane_centres_d_m.clear();
  in.escape_lane_centres_d_m = {0.5 * kLane};
  in.manoeuvre_target_d_m = 0.5 * kLane;  // the abort
  in.manoeuvre_time_s = 3.0;
  in.hdvs.push_back({scene_with_hdv(30.0, 1.5 * kLane, 5.0)});
  const PlannerConfig cfg = no_uncertainty();
  const ConstantVelocityPredictor cv;
  RoadGeometry road = two_lane_road();
  in.road = &road;
  const auto lane0_braking = [&](const PlannerResult& r) {
    for (std::size_t i = 0; i < r.candidates.size(); ++i) {
      if (r.candidates[i].kind == CandidateKind::kBraking &&
          std::abs(r.candidates[i].target_d_m - 0.5 * kLane) < 1e-9) {
        return static_cast<int>(i);
      }
    }
    return -1;
  };
  const PlannerResult open = plan_cycle(in, cv, straight(), cfg, vehicle::VehicleParams{});
  ASSERT_EQ(open.status, PlannerStatus::kFallbackBraking) << open.message;
  const int own = lane0_braking(open);
  ASSERT_GE(own, 0);
  const double stop_s = in.origin_arc_length_m + open.candidates[static_cast<std::size_t>(own)].path.back().s_m;
  EXPECT_EQ(open.chosen, own);  // the abort goes on: more room in lane 0
  // Lane 0 ends 4 m past the stop (the AV's centre), its front 1.75 m short of it.
  road.sections = {{stop_s + 4.0, {{0, kLane, 1.5 * kLane, 30.0}}}};
  const PlannerResult step = plan_cycle(in, cv, straight(), cfg, vehicle::VehicleParams{});
  EXPECT_NE(step.candidates[static_cast<std::size_t>(own)].rejection, RejectionReason::kOffRoad);
  EXPECT_EQ(step.chosen, own);
  // The same end across an 8 m junction, where the lane narrows from 4 m before the stop on.
  road.sections[0].taper_m = 8.0;
  const PlannerResult taper = plan_cycle(in, cv, straight(), cfg, vehicle::VehicleParams{});
  ASSERT_EQ(taper.status, PlannerStatus::kFallbackBraking) << taper.message;
  EXPECT_EQ(taper.candidates[static_cast<std::size_t>(own)].rejection, RejectionReason::kOffRoad);
  ASSERT_GE(taper.chosen, 0);
  const Candidate& chosen = taper.candidates[static_cast<std::size_t>(taper.chosen)];
  EXPECT_EQ(chosen.kind, CandidateKind::kBraking);
  EXPECT_NEAR(chosen.target_d_m, 1.5 * kLane, 1e-9);
}

namespace {

// Merge episode 733 of the scene student (docs/results.md, "The scene student's last violation"), in small:
// at 30 m/s the AV aborts its lane change 0.85 m across towards lane 1, still moving that way at 0.7 m/s, with
// a car 15 m behind in lane 1 at 30 m/s and a slower one 20 m ahead in lane 0. Nothing regular is feasible.
PlannerInput abort_input() {
  PlannerInput in = base_input(30.0);
  in.av.d_m = 0.5 * kLane + 0.85;
  in.av.vd_mps = 0.7;
  in.manoeuvre_target_d_m = 0.5 * kLane;  // the abort, with what remains of the lane change's 4.5 s
  in.manoeuvre_time_s = 4.3;
  in.hdvs.push_back({scene_with_hdv(-15.0, 1.5 * kLane, 30.0)});
  in.hdvs.push_back({scene_with_hdv(20.0, 0.5 * kLane, 20.0)});
  return in;
}

std::vector<int> braking_into(const PlannerResult& r, double d_m) {
  std::vector<int> out;
  for (std::size_t i = 0; i < r.candidates.size(); ++i) {
    if (r.candidates[i].kind == CandidateKind::kBraking && std::abs(r.candidates[i].target_d_m - d_m) < 1e-9) {
      out.push_back(static_cast<int>(i));
    }
  }
  return out;
}

}  // namespace

TEST(Planner, BrakingFallbackReturnsQuicklyFromAnAbortBesideAFasterCar) {
  const ConstantVelocityPredictor cv;
  const PlannerInput in = abort_input();
  // Off (the paper's): one braking per lane. The return takes 0.7 of the stop, and the car behind passes the
  // braking AV while it is still near the line.
  const PlannerConfig off = regular_braking(no_uncertainty());
  const PlannerResult r0 = plan_cycle(in, cv, straight(), off, vehicle::VehicleParams{});
  ASSERT_EQ(r0.status, PlannerStatus::kFallbackBraking) << r0.message;
  EXPECT_EQ(count_kind(r0, CandidateKind::kBraking), 2);
  const std::vector<int> own0 = braking_into(r0, 0.5 * kLane);
  ASSERT_EQ(own0.size(), 1u);
  EXPECT_EQ(r0.chosen, own0[0]);
  const double stop_s = SpeedProfile(30.0, 0.0, 0.0, off.braking_decel_mps2, off.braking_jerk_mps3).settle_time_s();
  const double regular_s = std::min(4.3, 0.7 * stop_s);
  EXPECT_NEAR(r0.candidates[own0[0]].lateral_time_s, regular_s, 1e-9);
  EXPECT_LT(r0.candidates[own0[0]].min_distance_margin_m, 0.0);
  // On (the code default and the shipped configs'): each lane's braking also as a return in half the time. Back in lane
  // 0 before the car behind comes alongside, it keeps its clearance, and the fallback takes it (the same lane: no
  // switch margin needed).
  const PlannerConfig on = no_uncertainty();
  ASSERT_DOUBLE_EQ(on.braking_quick_lateral_share, 0.5);
  const PlannerResult r1 = plan_cycle(in, cv, straight(), on, vehicle::VehicleParams{});
  ASSERT_EQ(r1.status, PlannerStatus::kFallbackBraking) << r1.message;
  EXPECT_EQ(count_kind(r1, CandidateKind::kBraking), 4);
  const std::vector<int> own1 = braking_into(r1, 0.5 * kLane);
  ASSERT_EQ(own1.size(), 2u);
  EXPECT_EQ(own1[0], own0[0]);  // the regular ones keep their places: the quick returns come last
  const Candidate& regular = r1.candidates[own1[0]];
  const Candidate& quick = r1.candidates[own1[1]];
  EXPECT_NEAR(regular.lateral_time_s, regular_s, 1e-9);
  EXPECT_NEAR(quick.lateral_time_s, std::max(on.braking_quick_min_lateral_s, 0.5 * regular_s), 1e-9);
  EXPECT_NEAR(regular.min_distance_margin_m, r0.candidates[own0[0]].min_distance_margin_m, 1e-12);
  EXPECT_GE(quick.min_distance_margin_m, 0.0);
  EXPECT_EQ(r1.chosen, own1[1]);
  // Late in the abort half of what remains is under the quick return's floor, which it takes instead.
  PlannerInput late = abort_input();
  late.manoeuvre_time_s = 2.0;
  const PlannerResult rl = plan_cycle(late, cv, straight(), on, vehicle::VehicleParams{});
  const std::vector<int> own_late = braking_into(rl, 0.5 * kLane);
  ASSERT_EQ(own_late.size(), 2u);
  EXPECT_NEAR(rl.candidates[own_late[0]].lateral_time_s, 2.0, 1e-9);
  EXPECT_NEAR(rl.candidates[own_late[1]].lateral_time_s, on.braking_quick_min_lateral_s, 1e-9);
  // At rest on the lane's centre a quick return is the regular braking's path: none is added for that lane.
  PlannerInput centred = abort_input();
  centred.av.d_m = 0.5 * kLane;
  centred.av.vd_mps = 0.0;
  centred.manoeuvre_time_s = 0.0;
  const PlannerResult rc = plan_cycle(centred, cv, straight(), on, vehicle::VehicleParams{});
  EXPECT_EQ(braking_into(rc, 0.5 * kLane).size(), 1u);
  EXPECT_EQ(braking_into(rc, 1.5 * kLane).size(), 2u);
}

class FailingPredictor final : public HdvPredictor {
 public:
  PredictionResult predict(const PredictionScene&, const std::vector<PlanPath>&) const override {
    PredictionResult r;
    r.status = PredictionStatus::kNonFinite;
    r.message = "NaN in output";
    return r;
  }
  std::string name() const override { return "failing"; }
  bool has_uncertainty() const override { return false; }
};

TEST(Planner, PredictionFailureBrakes) {
  PlannerInput in = base_input();
  in.hdvs.push_back({scene_with_hdv(30.0, 0.5 * kLane, 12.0)});
  const PlannerResult r = plan_cycle(in, FailingPredictor{}, straight(), PlannerConfig{}, vehicle::VehicleParams{});
  EXPECT_EQ(r.status, PlannerStatus::kPredictionFailed);
  EXPECT_EQ(r.candidates[r.chosen].kind, CandidateKind::kBraking);
  EXPECT_NE(r.message.find("NaN"), std::string::npos);
  EXPECT_FALSE(r.reference.empty());
}

TEST(Planner, InvalidInputBrakes) {
  PlannerInput in = base_input();
  in.av.vs_mps = std::nan("");
  const ConstantVelocityPredictor cv;
  const PlannerResult r = plan_cycle(in, cv, straight(), no_uncertainty(), vehicle::VehicleParams{});
  EXPECT_EQ(r.status, PlannerStatus::kInvalidInput);
  ASSERT_EQ(r.reference.size(), 51u);
  for (const ReferencePoint& p : r.reference) {
    EXPECT_TRUE(std::isfinite(p.x_m) && std::isfinite(p.speed_mps));
  }
}

TEST(Planner, ReferenceFollowsCurvedRoad) {
  const double radius = 300.0;
  std::vector<Point2> pts;
  for (int i = 0; i <= 400; ++i) {
    const double a = i * 0.005;
    pts.push_back({radius * std::sin(a), radius - radius * std::cos(a)});
  }
  const ReferenceLine arc(pts);
  PlannerInput in = base_input();
  in.target_lane_centres_d_m.clear();
  const ConstantVelocityPredictor cv;
  const PlannerResult r = plan_cycle(in, cv, arc, no_uncertainty(), vehicle::VehicleParams{});
  for (const ReferencePoint& p : r.reference) {
    EXPECT_NEAR(std::hypot(p.x_m, p.y_m - radius), radius - 1.75, 0.01);
  }
  // Lane keeping on the arc has the steady-state side slip of curvature 1/(R − d).
  EXPECT_GT(r.candidates[r.chosen].max_abs_side_slip_rad, 0.0);
}

/// A what-if predictor whose answer depends on the plan: the HDV (20 m ahead in the target lane at the AV's
/// speed) brakes hard into the AV's path for plans that end in the target lane, and keeps its speed for the
/// others. Only the lane changes may be rejected, and every one of them must be.
class CutInResponsePredictor final : public HdvPredictor {
 public:
  PredictionResult predict(const PredictionScene& scene, const std::vector<PlanPath>& plans) const override {
    PredictionResult r;
    const RoadState& now = scene.hdv_history[kHistoryPoints - 1];
    for (const PlanPath& plan : plans) {
      const bool changes_lane = plan.back().d_m > kLane;
      PredictedPath path;
      for (int k = 0; k < kHorizonPoints; ++k) {
        const double t = (k + 1) * kPredictorStep_s;
        const double braking = changes_lane ? 0.5 * 3.0 * t * t : 0.0;
        path[k] = {now.s_m + now.vs_mps * t - braking, now.d_m};
      }
      r.hdv.push_back(path);
    }
    ++calls_;
    return r;
  }
  std::string name() const override { return "cut_in_response"; }
  bool has_uncertainty() const override { return false; }
  mutable int calls_ = 0;
};

TEST(Planner, PlanDependentPredictionRejectsExactlyTheCandidatesItEndangers) {
  PlannerInput in = base_input();
  in.hdvs.push_back({scene_with_hdv(20.0, 1.5 * kLane, 20.0)});
  PlannerConfig cfg = no_uncertainty();
  cfg.target_speed_offsets_mps = {0.0};  // same speed as the HDV: only its braking can close the gap
  const CutInResponsePredictor predictor;
  const PlannerResult r = plan_cycle(in, predictor, straight(), cfg, vehicle::VehicleParams{});
  int lane_changes = 0;
  for (const Candidate& c : r.candidates) {
    if (c.kind == CandidateKind::kLaneChange) {
      ++lane_changes;
      EXPECT_EQ(c.rejection, RejectionReason::kSafetyDistance) << "delay " << c.start_delay_s;
    } else if (c.kind == CandidateKind::kLaneKeep) {
      EXPECT_TRUE(c.feasible());
    }
  }
  EXPECT_GT(lane_changes, 0);
  EXPECT_EQ(r.candidates[r.chosen].kind, CandidateKind::kLaneKeep);
  // With the same predictor the constant answer (no braking) leaves the lane changes feasible.
  const ConstantVelocityPredictor cv;
  const PlannerResult calm = plan_cycle(in, cv, straight(), cfg, vehicle::VehicleParams{});
  EXPECT_TRUE(std::any_of(calm.candidates.begin(), calm.candidates.end(),
                          [](const Candidate& c) { return c.kind == CandidateKind::kLaneChange && c.feasible(); }));
}

/// Counts the scenes it is asked about and fails for HDVs whose current d is above `fail_above_d`.
class SelectiveFailingPredictor final : public HdvPredictor {
 public:
  explicit SelectiveFailingPredictor(double fail_above_d) : fail_above_d_(fail_above_d) {}
  PredictionResult predict(const PredictionScene& scene, const std::vector<PlanPath>& plans) const override {
    ++scenes_seen_;
    if (scene.hdv_history[kHistoryPoints - 1].d_m > fail_above_d_) {
      PredictionResult r;
      r.status = PredictionStatus::kNonFinite;
      r.message = "NaN in output";
      return r;
    }
    return ConstantVelocityPredictor{}.predict(scene, plans);
  }
  std::vector<PredictionResult> predict_many(const std::vector<PredictionScene>& scenes,
                                             const std::vector<PlanPath>& plans) const override {
    ++batches_;
    return HdvPredictor::predict_many(scenes, plans);
  }
  std::string name() const override { return "selective"; }
  bool has_uncertainty() const override { return false; }
  mutable int scenes_seen_ = 0;
  mutable int batches_ = 0;

 private:
  double fail_above_d_;
};

TEST(Planner, InteractiveHdvsInOneBatchAndAFailedOneFallsBackToConstantVelocity) {
  PlannerInput in = base_input();
  in.hdvs.push_back({scene_with_hdv(30.0, 0.5 * kLane, 12.0), 4.5, 1.8, true, "slow"});
  in.hdvs.push_back({scene_with_hdv(-40.0, 1.5 * kLane, 20.0), 4.5, 1.8, true, "behind"});
  in.hdvs.push_back({scene_with_hdv(150.0, 0.5 * kLane, 20.0), 4.5, 1.8, false, "far"});
  const SelectiveFailingPredictor interactive(kLane);  // fails for the HDV in lane 1
  const ConstantVelocityPredictor fallback;
  const PlannerResult r =
      plan_cycle(in, PlannerPredictors{interactive, fallback}, straight(), no_uncertainty(), vehicle::VehicleParams{});
  EXPECT_EQ(interactive.batches_, 1);      // one batched call
  EXPECT_EQ(interactive.scenes_seen_, 2);  // the two interactive HDVs only
  EXPECT_EQ(r.prediction_fallbacks, 1);
  EXPECT_NE(r.message.find("HDV behind: selective failed (non_finite"), std::string::npos) << r.message;
  EXPECT_EQ(r.status, PlannerStatus::kPredictionFallback);  // planning goes on with constant velocity for that HDV
  ASSERT_EQ(r.predictions.size(), 3u);
  EXPECT_TRUE(r.predictions[1].ok());
  EXPECT_EQ(r.candidates[r.chosen].kind, CandidateKind::kLaneChange);
}

TEST(Planner, UncertaintyWithoutErrorRegionsIsAnError) {
  PlannerInput in = base_input();
  in.hdvs.push_back({scene_with_hdv(30.0, 0.5 * kLane, 12.0), 4.5, 1.8, true, "h"});
  PlannerConfig cfg;
  cfg.use_uncertainty = true;
  const ConstantVelocityPredictor bare;
  const PlannerResult r = plan_cycle(in, bare, straight(), cfg, vehicle::VehicleParams{});
  EXPECT_EQ(r.status, PlannerStatus::kPredictionFailed);
  EXPECT_NE(r.message.find("use_uncertainty"), std::string::npos) << r.message;
  EXPECT_EQ(r.candidates[r.chosen].kind, CandidateKind::kBraking);
}

TEST(Planner, CalibratedBiasShiftsTheRegion) {
  // The HDV 16 m ahead in the target lane (11.5 m between the boxes at the end of the lane change). A region
  // biased 10 m backwards (the HDV tends to fall behind its constant-velocity prediction) rejects the lane
  // change that the unbiased region of the same size (2 m along s) allows.
  PlannerInput in = base_input();
  in.hdvs.push_back({scene_with_hdv(16.0, 1.5 * kLane, 20.0)});
  PlannerConfig cfg;
  cfg.target_speed_offsets_mps = {0.0};
  cfg.start_delays_s = {0.0};
  std::vector<StepUncertainty> regions(kHorizonPoints, StepUncertainty{{1.0, 0.0, 0.04}, 2.0, {0.0, 0.0}});
  const ConstantVelocityPredictor unbiased(regions);
  for (auto& u : regions) {
    u.bias = {-10.0, 0.0};
  }
  const ConstantVelocityPredictor biased(regions);
  const PlannerResult a = plan_cycle(in, unbiased, straight(), cfg, vehicle::VehicleParams{});
  const PlannerResult b = plan_cycle(in, biased, straight(), cfg, vehicle::VehicleParams{});
  ASSERT_EQ(a.candidates[1].kind, CandidateKind::kLaneChange);
  EXPECT_TRUE(a.candidates[1].feasible()) << a.candidates[1].min_distance_margin_m;
  EXPECT_EQ(b.candidates[1].rejection, RejectionReason::kSafetyDistance);
}

TEST(Planner, RegionHorizonLimitsTheRegionsInTheConstraint) {
  // An HDV alongside in the next lane at the AV's speed (boxes 1.7 m apart across the road), its lateral 95 %
  // region growing as 2 × 0.3 m/s × t: 3 m at 5 s. Over the whole horizon the region rejects lane keeping;
  // with region_horizon_s = 1 s the constraint uses the region up to 1 s (0.6 m: margin 1.7 − 1 − 0.6) and
  // the prediction with S_saf after it (margin 0.7).
  PlannerInput in = base_input();
  in.target_lane_centres_d_m.clear();
  in.hdvs.push_back({scene_with_hdv(0.0, 1.5 * kLane, 20.0)});
  PlannerConfig cfg;
  cfg.target_speed_offsets_mps = {0.0};
  std::vector<StepUncertainty> regions;
  for (int k = 0; k < kHorizonPoints; ++k) {
    const double sigma = 0.3 * (k + 1) * kPredictorStep_s;
    regions.push_back({{0.01, 0.0, sigma * sigma}, 2.0, {0.0, 0.0}});
  }
  const ConstantVelocityPredictor cv(regions);
  const PlannerResult whole = plan_cycle(in, cv, straight(), cfg, vehicle::VehicleParams{});
  ASSERT_EQ(whole.candidates[0].kind, CandidateKind::kLaneKeep);
  EXPECT_EQ(whole.candidates[0].rejection, RejectionReason::kSafetyDistance);
  EXPECT_NEAR(whole.candidates[0].min_distance_margin_m, 1.7 - 1.0 - 3.0, 1e-9);
  cfg.region_horizon_s = 1.0;
  const PlannerResult short_horizon = plan_cycle(in, cv, straight(), cfg, vehicle::VehicleParams{});
  EXPECT_TRUE(short_horizon.candidates[0].feasible());
  EXPECT_NEAR(short_horizon.candidates[0].min_distance_margin_m, 1.7 - 1.0 - 0.6, 1e-9);
  // O_saf still sees the regions over the whole horizon.
  EXPECT_DOUBLE_EQ(short_horizon.candidates[0].indicators.safety, whole.candidates[0].indicators.safety);
  cfg.region_horizon_s = 0.0;
  const PlannerResult none = plan_cycle(in, cv, straight(), cfg, vehicle::VehicleParams{});
  EXPECT_NEAR(none.candidates[0].min_distance_margin_m, 1.7 - 1.0, 1e-9);
}

TEST(Planner, AtAStandstillTheLateralMotionWaitsForSpeed) {
  // The AV stopped 5 cm off its lane centre (as the braking fallback leaves it at a lane's end), nothing
  // around. A quintic timed from the standstill demands an unbounded curvature at the start: with the
  // paper's candidates (lateral_start_speed_mps 0) every regular candidate fails the side-slip limit (lane
  // keeping at 0 m/s too: it would move sideways without moving along) and the AV could only brake,
  // forever. With the rule, lateral motion starts once the speed profile reaches 1 m/s, and lane keeping
  // that stays slower holds its offset.
  PlannerInput in = base_input(0.0);
  in.av.d_m = 0.5 * kLane + 0.05;
  PlannerConfig cfg = no_uncertainty();
  cfg.lateral_start_speed_mps = 0.0;
  const ConstantVelocityPredictor cv;
  const PlannerResult paper = plan_cycle(in, cv, straight(), cfg, vehicle::VehicleParams{});
  EXPECT_EQ(paper.feasible_count, 0);
  EXPECT_EQ(paper.status, PlannerStatus::kFallbackBraking);
  cfg.lateral_start_speed_mps = 1.0;
  const PlannerResult r = plan_cycle(in, cv, straight(), cfg, vehicle::VehicleParams{});
  EXPECT_EQ(r.status, PlannerStatus::kOk);
  EXPECT_GT(r.feasible_count, 0);
  int checked = 0;
  for (const Candidate& c : r.candidates) {
    if (c.kind == CandidateKind::kBraking) {
      continue;
    }
    if (c.target_speed_mps < 1.0) {
      if (c.kind == CandidateKind::kLaneKeep) {
        EXPECT_DOUBLE_EQ(sample(c, 5.0).d_m, in.av.d_m);  // held
        EXPECT_TRUE(c.feasible());
      } else {
        EXPECT_EQ(c.rejection, RejectionReason::kSideSlip);  // a lane change without moving along
      }
      continue;
    }
    // No lateral motion before the speed reaches 1 m/s, and the motion starts from there.
    double t_reach = 0.0;
    while (sample(c, t_reach).vs_mps < 1.0) {
      t_reach += 0.05;
    }
    EXPECT_GE(c.start_delay_s, t_reach - 0.05 - 1e-9);
    EXPECT_NEAR(sample(c, 0.5 * t_reach).d_m, in.av.d_m, 1e-12);
    ++checked;
  }
  EXPECT_GT(checked, 0);
  // The AV can move off again in its lane (the grid's speeds are relative to the current one: a lane change
  // becomes feasible at speed).
  EXPECT_TRUE(std::any_of(r.candidates.begin(), r.candidates.end(), [](const Candidate& c) {
    return c.kind == CandidateKind::kLaneKeep && c.target_speed_mps > 1.0 && c.feasible();
  }));
}

TEST(Planner, TheFrontBumperMustNotPassTheLanesEnd) {
  // The AV's lane ends 10 m ahead of its centre (the road keeps only lane 1 from there). Keeping the lane at
  // 1.7 m/s brings the centre to 8.5 m at 5 s, short of the end, but the front (2.25 m ahead of it) past it:
  // off the road (SUMO loses a car whose front runs into the end of its lane). At 1.0 m/s the front stays
  // on the road.
  RoadGeometry road = two_lane_road();
  road.sections = {{110.0, {{1, kLane, 1.5 * kLane, 30.0}}}};
  PlannerConfig cfg = no_uncertainty();
  cfg.target_speed_offsets_mps = {0.0};
  const ConstantVelocityPredictor cv;
  for (const auto& [speed, on_road] : {std::pair{1.7, false}, std::pair{1.0, true}}) {
    PlannerInput in = base_input(speed);
    in.target_lane_centres_d_m.clear();
    in.road = &road;
    const PlannerResult r = plan_cycle(in, cv, straight(), cfg, vehicle::VehicleParams{});
    ASSERT_EQ(r.candidates[0].kind, CandidateKind::kLaneKeep);
    EXPECT_EQ(r.candidates[0].rejection, on_road ? RejectionReason::kNone : RejectionReason::kOffRoad) << speed;
  }
}

TEST(Planner, DistanceConstraintUsesTheClearanceBetweenTheBoxes) {
  // An HDV diagonally ahead (4.9 m along the road, 2.6 m across, same speed): the boxes are 0.4 m apart
  // along the road and 0.8 m across, 0.894 m corner to corner, so keeping the lane violates S_saf = 1 m by
  // 0.106 m at every sample. (Measured along the line between the centres it would look like 1.7 m.)
  PlannerInput in = base_input();
  in.target_lane_centres_d_m.clear();
  in.hdvs.push_back({scene_with_hdv(4.9, 0.5 * kLane + 2.6, 20.0)});
  PlannerConfig cfg = no_uncertainty();
  cfg.target_speed_offsets_mps = {0.0};
  const ConstantVelocityPredictor cv;
  const PlannerResult r = plan_cycle(in, cv, straight(), cfg, vehicle::VehicleParams{});
  ASSERT_EQ(r.candidates[0].kind, CandidateKind::kLaneKeep);
  EXPECT_EQ(r.candidates[0].rejection, RejectionReason::kSafetyDistance);
  EXPECT_NEAR(r.candidates[0].min_distance_margin_m, std::hypot(0.4, 0.8) - 1.0, 1e-9);
}

TEST(Planner, DistanceConstraintTurnsTheAvBoxWithItsDirectionOfTravel) {
  // An HDV level with the AV two lanes to the left, at the same speed, while the AV changes lane towards it:
  // at every sample the lateral clearance is that of the AV's box turned by its direction of travel (its
  // road-aligned bounding box), so the margin is below the road-aligned one during the manoeuvre.
  PlannerInput in = base_input();
  in.target_lane_centres_d_m = {1.5 * kLane};
  in.hdvs.push_back({scene_with_hdv(0.0, 2.5 * kLane + 0.2, 20.0)});
  PlannerConfig cfg = no_uncertainty();
  cfg.target_speed_offsets_mps = {0.0};
  cfg.lane_change_times_s = {3.0};
  cfg.start_delays_s = {0.0};
  const ConstantVelocityPredictor cv;
  const vehicle::VehicleParams veh;
  const PlannerResult r = plan_cycle(in, cv, straight(), cfg, veh);
  const auto it = std::find_if(r.candidates.begin(), r.candidates.end(),
                               [](const Candidate& c) { return c.kind == CandidateKind::kLaneChange; });
  ASSERT_NE(it, r.candidates.end());
  const Candidate& c = *it;
  const double hl = 0.5 * veh.length_m, hw = 0.5 * veh.width_m;
  double expected = std::numeric_limits<double>::infinity(), aligned = expected, largest_yaw = 0.0;
  for (int k = 0; k < kHorizonPoints; ++k) {
    const double yaw = std::abs(c.path_yaw_rad[k]);
    largest_yaw = std::max(largest_yaw, yaw);
    const double lateral = std::abs(2.5 * kLane + 0.2 - c.path[k].d_m) - hw;  // the HDV's half width = the AV's
    const double along = std::abs(c.path[k].s_m - 20.0 * (k + 1) * kPredictorStep_s) - hl;
    const auto gap = [&](double av_hl, double av_hw) {
      return std::hypot(std::max(0.0, along + hl - av_hl - hl), std::max(0.0, lateral - av_hw));
    };
    expected =
        std::min(expected, gap(hl * std::cos(yaw) + hw * std::sin(yaw), hl * std::sin(yaw) + hw * std::cos(yaw)) -
                               cfg.safe_distance_m);
    aligned = std::min(aligned, gap(hl, hw) - cfg.safe_distance_m);
  }
  EXPECT_GT(largest_yaw, 0.05);
  EXPECT_NEAR(c.min_distance_margin_m, expected, 1e-9);
  EXPECT_LT(c.min_distance_margin_m, aligned - 1e-3);  // the closest sample is still turning (0.894 vs 0.900 m)
}

TEST(Planner, ConfigLoadNamesBadKeys) {
  auto doc = config::Document::from_string(
      "planner:\n  reference_step_s: 0.07\n  weight_safety: -1\n  lane_change_time_s: 4\n"
      "  braking_lateral_share: 0\n  region_horizon_s: 6\n  braking_quick_lateral_share: 1\n",
      "p.yaml");
  PlannerConfig cfg;
  load(doc.root().section("planner"), cfg);
  try {
    doc.finish();
    FAIL();
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("planner.reference_step_s"), std::string::npos) << m;
    EXPECT_NE(m.find("planner.weight_safety"), std::string::npos) << m;
    EXPECT_NE(m.find("planner.lane_change_time_s"), std::string::npos) << m;
    EXPECT_NE(m.find("planner.braking_lateral_share"), std::string::npos) << m;
    EXPECT_NE(m.find("planner.region_horizon_s"), std::string::npos) << m;
    EXPECT_NE(m.find("planner.braking_quick_lateral_share"), std::string::npos) << m;  // [0, 1): 1 is no quicker
  }
}

// Braking into another lane must leave every HDV behind in that lane its stopping distance (RSS), whatever the
// predictions say: the AV at 30 m/s braking at 6 m/s^2 stops in 75 m; an HDV at 35 m/s reacting after 1 s and
// braking at 4 m/s^2 needs 35 + 153.1 = 188.1 m, so the escape needs a gap of 113.1 m. The collisions of
// docs/roads.md: the fallback braked into the next lane in front of a faster car 11 m behind.
TEST(Planner, BrakingIntoAnotherLaneLeavesTheFollowerThereItsStoppingDistance) {
  PlannerInput in = base_input(30.0);
  PlannerConfig cfg = regular_braking(no_uncertainty());
  Candidate escape;
  escape.target_d_m = 1.5 * kLane;
  Candidate own;
  own.target_d_m = 0.5 * kLane;
  const double half_lengths = 4.5;  // both 4.5 m long
  const double needed = 35.0 * 1.0 + 35.0 * 35.0 / 8.0 - 30.0 * 30.0 / 12.0;
  for (const double gap : {needed - 0.5, needed + 0.5}) {
    in.hdvs = {{scene_with_hdv(-(gap + half_lengths), 1.5 * kLane, 35.0)}};
    EXPECT_EQ(detail::cuts_in_front_of_a_follower(escape, in, cfg, 4.5), gap < needed) << gap;
    EXPECT_FALSE(detail::cuts_in_front_of_a_follower(own, in, cfg, 4.5)) << gap;  // the AV's own lane
  }
  // A follower in the AV's own lane, or an HDV ahead in the other lane, does not count; 0 turns it off.
  in.hdvs = {{scene_with_hdv(-20.0, 0.5 * kLane, 35.0)}, {scene_with_hdv(20.0, 1.5 * kLane, 35.0)}};
  EXPECT_FALSE(detail::cuts_in_front_of_a_follower(escape, in, cfg, 4.5));
  in.hdvs = {{scene_with_hdv(-20.0, 1.5 * kLane, 35.0)}};
  EXPECT_TRUE(detail::cuts_in_front_of_a_follower(escape, in, cfg, 4.5));
  cfg.braking_escape_follower_decel_mps2 = 0.0;
  EXPECT_FALSE(detail::cuts_in_front_of_a_follower(escape, in, cfg, 4.5));
  // In the fallback: at 35 m/s a fast car closes in behind in the AV's lane and a slow one is ahead in both
  // lanes. The other lane has room by the predictions (its car 92 m behind at 36 m/s reaches the AV's stopping
  // point only after the 5 s horizon), but that car needs 96 m to stop behind the braking AV. Without the check
  // the AV brakes into its way.
  PlannerInput fast = base_input(35.0);
  fast.hdvs = {{scene_with_hdv(-60.0, 0.5 * kLane, 45.0)},
               {scene_with_hdv(50.0, 0.5 * kLane, 22.0)},
               {scene_with_hdv(55.0, 1.5 * kLane, 15.0)},
               {scene_with_hdv(-92.0, 1.5 * kLane, 36.0)}};
  const ConstantVelocityPredictor cv;
  PlannerConfig on = regular_braking(no_uncertainty());
  const PlannerResult r = plan_cycle(fast, cv, straight(), on, vehicle::VehicleParams{});
  ASSERT_EQ(r.status, PlannerStatus::kFallbackBraking) << r.message;
  const Candidate& into = r.candidates.back();
  ASSERT_DOUBLE_EQ(into.target_d_m, 1.5 * kLane);
  EXPECT_GT(into.min_distance_margin_m, r.candidates[r.candidates.size() - 2].min_distance_margin_m + 1.0);
  EXPECT_TRUE(detail::cuts_in_front_of_a_follower(into, fast, on, 4.5));
  EXPECT_DOUBLE_EQ(r.candidates[r.chosen].target_d_m, 0.5 * kLane);
  PlannerConfig off = on;
  off.braking_escape_follower_decel_mps2 = 0.0;
  const PlannerResult o = plan_cycle(fast, cv, straight(), off, vehicle::VehicleParams{});
  EXPECT_DOUBLE_EQ(o.candidates[o.chosen].target_d_m, 1.5 * kLane);
}

}  // namespace
}  // namespace iaplan::plan
