#include "sim/metrics.hpp"

#include "iaplan/common/box.hpp"

#include <algorithm>
#include <cmath>

namespace iaplan::sim {
namespace {

// Velocity component along the road at the vehicle's arc length.
double along_road_mps(const RoadGeometry& road, const OtherVehicle& v) {
  return v.speed_mps * std::cos(v.heading_rad - road.reference.heading_rad(v.frenet.s_m));
}

double across_road_mps(const RoadGeometry& road, const OtherVehicle& v, double course_rad) {
  return v.speed_mps * std::sin(course_rad - road.reference.heading_rad(v.frenet.s_m));
}

}  // namespace

MetricsObserver::MetricsObserver(const MetricsConfig& config, const RoadGeometry& road, const EpisodeSpec& spec,
                                 double step_s)
    : config_(config),
      road_(road),
      step_s_(step_s),
      spec_(spec),
      origin_d_m_(road.lane(spec.ego_start_s_m, spec.ego_lane).centre_d_m),
      target_d_m_(road.lane(spec.ego_start_s_m, spec.ego_target_lane).centre_d_m) {}

void MetricsObserver::observe_courtesy(const Snapshot& snap) {
  const OtherVehicle& av = snap.ego();
  // Progress, and standing still after the request.
  speed_sum_ += av.speed_mps;
  ++speed_samples_;
  s_by_time_.emplace_back(snap.time_s, av.frenet.s_m);
  const bool requested = spec_.ego_changes_lane && snap.time_s >= spec_.ego_trigger_s;
  stood_still_ = stood_still_ || (requested && av.speed_mps < 0.5);
  // Manoeuvres begun towards the target lane and given up.
  if (requested && std::abs(target_d_m_ - origin_d_m_) > 1e-6) {
    const double progress = (av.frenet.d_m - origin_d_m_) / (target_d_m_ - origin_d_m_);
    if (!committed_ && progress >= 0.25 && progress < 0.9) {
      committed_ = true;
    } else if (committed_ && progress >= 0.9) {
      committed_ = false;  // completed
    } else if (committed_ && progress <= 0.1) {
      committed_ = false;
      ++m_.aborted_manoeuvres;
    }
  }
  // The deceleration of an HDV whose nearest leader in its lane is the AV.
  for (const auto& [id, follower] : snap.vehicles) {
    if (id == kEgoId || follower.lane_index != av.lane_index || follower.frenet.s_m >= av.frenet.s_m) {
      continue;
    }
    bool av_leads = true;
    for (const auto& [other_id, other] : snap.vehicles) {
      if (other_id != kEgoId && other_id != id && other.lane_index == follower.lane_index &&
          other.frenet.s_m > follower.frenet.s_m && other.frenet.s_m < av.frenet.s_m) {
        av_leads = false;
        break;
      }
    }
    if (av_leads) {
      m_.max_imposed_decel_mps2 = std::max(m_.max_imposed_decel_mps2, -follower.accel_mps2);
    }
  }
}

void MetricsObserver::observe(const Snapshot& snap, const VehicleRecord& av_row, const AvDiagnostics& diagnostics) {
  observe_courtesy(snap);
  const OtherVehicle& av = snap.ego();
  const OrientedBox av_box{av.x_m, av.y_m, av.heading_rad, av.length_m, av.width_m};
  const double course = av_row.heading_rad + std::atan2(av_row.vy_mps, std::max(av_row.vx_mps, 0.1));
  const double av_vs = along_road_mps(road_, av);
  const double av_vd = across_road_mps(road_, av, course);
  for (const auto& [id, other] : snap.vehicles) {
    if (id == kEgoId) {
      continue;
    }
    const OrientedBox box{other.x_m, other.y_m, other.heading_rad, other.length_m, other.width_m};
    const double clearance = box_distance_m(av_box, box);
    m_.min_distance_m = std::min(m_.min_distance_m, clearance);
    m_.safety_violation = m_.safety_violation || clearance < config_.safe_distance_m;
    // Time to collision with a vehicle that overlaps the AV laterally (road frame), when closing in.
    const double ds = other.frenet.s_m - av.frenet.s_m;
    const double dd = other.frenet.d_m - av.frenet.d_m;
    if (std::abs(dd) < 0.5 * (av.width_m + other.width_m)) {
      const double gap = std::abs(ds) - 0.5 * (av.length_m + other.length_m);
      const double closing = ds > 0.0 ? av_vs - along_road_mps(road_, other) : along_road_mps(road_, other) - av_vs;
      if (gap <= 0.0) {
        m_.min_ttc_s = 0.0;
      } else if (closing > 1e-3) {
        m_.min_ttc_s = std::min(m_.min_ttc_s, gap / closing);
      }
    }
    // First contact with this vehicle: at fault unless rear-ended while in its own lane (nuPlan's rule).
    if (boxes_overlap(av_box, box) && colliding_.insert(id).second) {
      m_.collision = true;
      const bool rear_ended =
          ds < 0.0 && other.lane_index == av.lane_index && std::abs(av_vd) < config_.in_lane_lateral_speed_mps;
      m_.at_fault_collision = m_.at_fault_collision || !rear_ended;
    }
  }

  // Room to the road's edges: the box corners in the road frame.
  {
    const double c = std::cos(av.heading_rad);
    const double sn = std::sin(av.heading_rad);
    for (const double fx : {0.5, -0.5}) {
      for (const double fy : {0.5, -0.5}) {
        const Point2 corner{av.x_m + fx * av.length_m * c - fy * av.width_m * sn,
                            av.y_m + fx * av.length_m * sn + fy * av.width_m * c};
        const Frenet f = road_.reference.to_frenet(corner);
        const double margin =
            std::min(road_.drivable_left_edge_d_m(f.s_m) - f.d_m, f.d_m - road_.drivable_right_edge_d_m(f.s_m));
        m_.min_road_edge_margin_m = std::min(m_.min_road_edge_margin_m, margin);
      }
    }
  }

  // Stability and comfort of the AV's own motion.
  m_.max_abs_beta_rad =
      std::max(m_.max_abs_beta_rad, std::abs(std::atan2(av_row.vy_mps, std::max(av_row.vx_mps, 0.1))));
  m_.max_abs_yaw_rate_radps = std::max(m_.max_abs_yaw_rate_radps, std::abs(av_row.yaw_rate_radps));
  if (have_last_) {
    const double heading_rate = std::remainder(course - last_course_rad_, 2.0 * M_PI) / step_s_;
    heading_rate_sq_sum_ += heading_rate * heading_rate;
    ++steps_;
    const double lat_accel = (av_row.vy_mps - last_vy_mps_) / step_s_ + av_row.vx_mps * av_row.yaw_rate_radps;
    m_.max_abs_lat_accel_mps2 = std::max(m_.max_abs_lat_accel_mps2, std::abs(lat_accel));
    if (have_accel_) {
      m_.max_abs_lat_jerk_mps3 =
          std::max(m_.max_abs_lat_jerk_mps3, std::abs(lat_accel - last_lat_accel_mps2_) / step_s_);
    }
    last_lat_accel_mps2_ = lat_accel;
    have_accel_ = true;
  }
  have_last_ = true;
  last_course_rad_ = course;
  last_vy_mps_ = av_row.vy_mps;

  // The policy's own account.
  if (std::isfinite(diagnostics.tracking_error_m)) {
    tracking_sq_sum_ += diagnostics.tracking_error_m * diagnostics.tracking_error_m;
    ++tracking_samples_;
  }
  m_.mpc_fallbacks += diagnostics.mpc_fallback ? 1 : 0;
  m_.mpc_unchecked_constraints += diagnostics.mpc_unchecked_constraints;
  m_.mpc_iterations += std::max(diagnostics.mpc_iterations, 0);
  if (diagnostics.replanned) {
    m_.planner_fallbacks += diagnostics.planner_fallback ? 1 : 0;
    m_.prediction_fallbacks += diagnostics.prediction_fallbacks;
    m_.hdvs_beyond_perception += diagnostics.hdvs_beyond_perception;
  }
}

void MetricsObserver::finish(const EpisodeSpec& spec, EpisodeResult& result) const {
  EpisodeMetrics m = m_;
  m.min_ttc_s = std::min(m.min_ttc_s, config_.ttc_cap_s);
  m.comfort_heading_rate_sq = steps_ > 0 ? heading_rate_sq_sum_ / steps_ : 0.0;
  if (tracking_samples_ > 0) {
    m.rms_tracking_error_m = std::sqrt(tracking_sq_sum_ / tracking_samples_);
  }
  if (result.road_departure.happened) {
    m.road_departure = true;
    m.road_departure_time_s = result.road_departure.time_s;
    m.road_departure_x_m = result.road_departure.x_m;
    m.road_departure_y_m = result.road_departure.y_m;
    m.road_departure_d_m = result.road_departure.frenet.d_m;
  }
  m.crash = m.collision || m.road_departure;
  m.lane_change_completed = result.ego_lane_change_done;
  if (result.ego_lane_change_done && result.ego_lane_change_time_s >= 0.0) {
    m.lane_change_time_s = std::max(0.0, result.ego_lane_change_time_s - spec.ego_trigger_s);
    // Road travelled from the request to the lane centre.
    double s_request = std::numeric_limits<double>::quiet_NaN();
    double s_done = std::numeric_limits<double>::quiet_NaN();
    for (const auto& [t, s] : s_by_time_) {
      if (std::isnan(s_request) && t >= spec.ego_trigger_s - 1e-9) s_request = s;
      if (std::isnan(s_done) && t >= result.ego_lane_change_time_s - 1e-9) s_done = s;
    }
    m.lane_change_distance_m = s_done - s_request;
  }
  m.merge_success = m.lane_change_completed && !m.crash;
  m.frozen = !m.crash && (stood_still_ || !m.lane_change_completed) && spec.ego_changes_lane;
  m.imposed_hard_braking = m.max_imposed_decel_mps2 >= kHardBraking_mps2;
  m.mean_speed_mps = speed_samples_ > 0 ? speed_sum_ / speed_samples_ : 0.0;
  result.metrics = m;
}

}  // namespace iaplan::sim
