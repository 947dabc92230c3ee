#include "iaplan/sim/policy.hpp"

#include <algorithm>
#include <cmath>

namespace iaplan::sim {

ScriptedLaneChangePolicy::ScriptedLaneChangePolicy(ScriptedPolicyConfig config, vehicle::VehicleParams vehicle)
    : config_(config), vehicle_(vehicle) {}

void ScriptedLaneChangePolicy::reset() {
  started_ = false;
  target_centre_d_m_ = std::numeric_limits<double>::quiet_NaN();
  start_time_s_ = 0.0;
  start_d_m_ = 0.0;
  end_d_m_ = 0.0;
  cruise_speed_mps_ = -1.0;
}

AvCommand ScriptedLaneChangePolicy::step(const AvObservation& obs) {
  const RoadGeometry& road = *obs.road;
  const double speed = std::max(obs.av.vx_mps, 0.0);
  if (cruise_speed_mps_ < 0.0) {
    cruise_speed_mps_ = config_.target_speed_factor * speed;
  }
  const int current_lane = std::max(obs.av_lane, 0);
  const auto& lanes = road.lanes_at(obs.av_frenet.s_m);
  if (!started_) {
    end_d_m_ =
        lanes[static_cast<std::size_t>(std::clamp(current_lane, 0, static_cast<int>(lanes.size()) - 1))].centre_d_m;
    start_d_m_ = end_d_m_;
  }
  // A (new) lane to reach: start the quintic from where the AV is.
  // A lane is told apart by its centre offset, which stays where lane indices shift along the route.
  const double target_d_m = obs.target_lane_centre_d_m;
  if (obs.lane_change_requested && std::isfinite(target_d_m) &&
      (!started_ || !(std::abs(target_d_m - target_centre_d_m_) < 0.5))) {
    started_ = true;
    target_centre_d_m_ = target_d_m;
    start_time_s_ = obs.time_s;
    start_d_m_ = obs.av_frenet.d_m;
    end_d_m_ = target_d_m;
  }

  // Reference lateral offset, its rate and second derivative (quintic, Eq. 7 in time).
  double d_ref = end_d_m_;
  double d_dot = 0.0;
  double d_ddot = 0.0;
  if (started_) {
    const double T = config_.lane_change_time_s;
    const double tau = std::clamp((obs.time_s - start_time_s_) / T, 0.0, 1.0);
    const double H = end_d_m_ - start_d_m_;
    const double t2 = tau * tau;
    const double t3 = t2 * tau;
    d_ref = start_d_m_ + H * (10.0 * t3 - 15.0 * t3 * tau + 6.0 * t3 * t2);
    d_dot = H / T * (30.0 * t2 - 60.0 * t3 + 30.0 * t2 * t2);
    d_ddot = H / (T * T) * (60.0 * tau - 180.0 * t2 + 120.0 * t3);
  }

  // Cascade: heading command from the lateral error, steering from the heading error plus feedforward.
  const double v = std::max(speed, 1.0);
  const double road_heading = road.reference.heading_rad(obs.av_frenet.s_m);
  const double course = obs.av.yaw_rad + std::atan2(obs.av.vy_mps, std::max(obs.av.vx_mps, 0.1));
  const double rel_course = std::remainder(course - road_heading, 2.0 * M_PI);
  const double theta_ref = std::atan2(d_dot, v);
  const double theta_cmd = theta_ref + std::atan(config_.lateral_gain_1ps * (d_ref - obs.av_frenet.d_m) / v);
  const double wheelbase = vehicle::wheelbase_m(vehicle_);
  const double curvature_ff = road.reference.curvature_1pm(obs.av_frenet.s_m) + d_ddot / (v * v);
  const double yaw_rate_cmd =
      v * curvature_ff + config_.heading_gain_1ps * std::remainder(theta_cmd - rel_course, 2.0 * M_PI);
  // Steady-state steering for that yaw rate, including the understeer gradient.
  double steer = yaw_rate_cmd / v * wheelbase * (1.0 + vehicle::understeer_gradient_s2pm2(vehicle_) * v * v);
  steer = std::clamp(steer, -vehicle_.max_steer_rad, vehicle_.max_steer_rad);

  double accel = config_.speed_gain_1ps * (std::max(0.0, cruise_speed_mps_ + obs.speed_change_mps) - speed);
  accel = std::clamp(accel, vehicle_.min_accel_mps2, vehicle_.max_accel_mps2);

  AvCommand cmd;
  cmd.input.ax_mps2 = accel;
  cmd.input.steer_rad = steer;
  cmd.diagnostics.mpc_status = "scripted";
  return cmd;
}

}  // namespace iaplan::sim
