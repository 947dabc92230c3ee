// Planner + MPC + nonlinear plant on a straight three-lane road: the AV (20 m/s, lane 0) comes up behind a
// slow HDV (12 m/s) and must change to lane 1. The planner replans every 0.5 s with the constant-velocity
// predictor; the MPC tracks the latest reference at 10 Hz.
#include "iaplan/control/mpc.hpp"
#include "iaplan/plan/constant_velocity_predictor.hpp"
#include "iaplan/plan/planner.hpp"

#include "build_kind.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

namespace iaplan {
namespace {

constexpr double kLane = 3.5;

PredictionScene hdv_scene(double s_now, double d, double vs) {
  PredictionScene scene;
  for (int i = 0; i < kHistoryPoints; ++i) {
    const double t = (i - (kHistoryPoints - 1)) * kPredictorStep_s;
    scene.hdv_history[i] = {s_now + vs * t, d, vs, 0.0};
    scene.hdv_history_valid[i] = true;
  }
  return scene;
}

struct Overtake {
  double final_y_m = 0.0;
  double final_gap_m = 0.0;  ///< AV ahead of the HDV (centres) at the end
  double min_gap_m = 1e9;
  int mpc_fallbacks = 0;
  int planner_not_ok = 0;
  bool changed_lane = false;
};

Overtake overtake(const control::MpcConfig& mcfg, const plan::PlannerConfig& pcfg) {
  const vehicle::VehicleParams veh;
  control::MpcController mpc(mcfg, veh);
  const plan::ConstantVelocityPredictor predictor;
  const ReferenceLine road = ReferenceLine::straight({0.0, 0.0}, 0.0, 3000.0);

  vehicle::State av;
  av.x_m = 0.0;
  av.y_m = 0.5 * kLane;
  av.vx_mps = 20.0;
  double hdv_x = 45.0;
  const double hdv_v = 12.0;

  std::vector<control::ReferenceSample> reference;
  double plan_time = 0.0;
  double min_gap = 1e9;
  int fallbacks = 0;
  int planner_not_ok = 0;
  bool changed_lane = false;
  double prev_vd = 0.0;
  for (int k = 0; k < 120; ++k) {
    const double t = 0.1 * k;
    if (k % 5 == 0) {
      plan::PlannerInput in;
      const double vs = av.vx_mps * std::cos(av.yaw_rad) - av.vy_mps * std::sin(av.yaw_rad);
      const double vd = av.vx_mps * std::sin(av.yaw_rad) + av.vy_mps * std::cos(av.yaw_rad);
      in.av = {0.0, av.y_m, vs, vd};
      in.av_accel_d_mps2 = k == 0 ? 0.0 : (vd - prev_vd) / 0.5;
      prev_vd = vd;
      const bool in_lane_1 = av.y_m > kLane;
      in.current_lane_centre_d_m = in_lane_1 ? 1.5 * kLane : 0.5 * kLane;
      if (!in_lane_1) {
        in.target_lane_centres_d_m = {1.5 * kLane};
      }
      in.speed_limit_mps = 25.0;
      in.desired_speed_mps = 20.0;
      in.origin_arc_length_m = av.x_m;
      in.hdvs.push_back({hdv_scene(hdv_x - av.x_m, 0.5 * kLane, hdv_v)});
      const plan::PlannerResult r = plan::plan_cycle(in, predictor, road, pcfg, veh);
      planner_not_ok += r.status == plan::PlannerStatus::kOk ? 0 : 1;
      reference.clear();
      for (const plan::ReferencePoint& p : r.reference) {
        reference.push_back({p.t_s, p.x_m, p.y_m, p.speed_mps, p.heading_rad});
      }
      plan_time = t;
    }
    std::vector<control::ReferenceSample> now = reference;
    for (control::ReferenceSample& s : now) {
      s.t_s -= t - plan_time;  // the reference was planned at plan_time
    }
    const control::MpcResult u = mpc.solve(av, now);
    fallbacks += u.ok() ? 0 : 1;
    av = vehicle::step_plant(av, u.command, 0.1, veh);
    hdv_x += hdv_v * 0.1;
    // Gap between the (axis-aligned) boxes when they overlap laterally.
    const double lateral = std::abs(av.y_m - 0.5 * kLane);
    if (lateral < 0.5 * (veh.width_m + 1.8)) {
      min_gap = std::min(min_gap, std::abs(hdv_x - av.x_m) - 0.5 * (veh.length_m + 4.5));
    }
    changed_lane = changed_lane || av.y_m > 1.5 * kLane - 0.2;
  }
  Overtake out;
  out.final_y_m = av.y_m;
  out.final_gap_m = av.x_m - hdv_x;
  out.min_gap_m = min_gap;
  out.mpc_fallbacks = fallbacks;
  out.planner_not_ok = planner_not_ok;
  out.changed_lane = changed_lane;
  return out;
}

TEST(ClosedLoop, PlannerAndMpcOvertakeSlowLeader) {
  plan::PlannerConfig pcfg;
  pcfg.use_uncertainty = false;
  // Each backend (no MPC fallback allowed), and Ipopt in the real-time mode with the 20 ms deadline: on a
  // loaded machine a few solves may be late and use the MPC's fallback, which must not change the outcome.
  // Those are counted, not asserted.
  control::MpcConfig dense;
  control::MpcConfig ipopt;
  ipopt.solver = control::MpcSolver::kIpopt;
  control::MpcConfig real_time = ipopt;
  real_time.real_time = true;
  for (const control::MpcConfig& cfg : {dense, ipopt, real_time}) {
    const bool timed = cfg.real_time;
    if (timed && test::kSanitizedBuild) {
      continue;  // the real-time mode only in the product's build (build_kind.hpp)
    }
    SCOPED_TRACE(std::string(to_string(cfg.solver)) + (timed ? ", real time" : ""));
    const Overtake r = overtake(cfg, pcfg);
    if (timed) {
      ::testing::Test::RecordProperty("real_time_mpc_fallbacks", r.mpc_fallbacks);
      std::printf("[ real time ] %d of 120 MPC solves fell back\n", r.mpc_fallbacks);
    } else {
      EXPECT_EQ(r.mpc_fallbacks, 0);
    }
    EXPECT_EQ(r.planner_not_ok, 0);
    EXPECT_TRUE(r.changed_lane);
    EXPECT_NEAR(r.final_y_m, 1.5 * kLane, 0.2);
    EXPECT_GT(r.min_gap_m, pcfg.safe_distance_m);
    EXPECT_GT(r.final_gap_m, 0.0);  // overtaken
  }
}

}  // namespace
}  // namespace iaplan
