#include "sim/observers.hpp"

#include "iaplan/common/box.hpp"

#include <algorithm>
#include <cmath>

namespace iaplan::sim {

void EpisodeLog::record(const Snapshot& snap, const std::map<std::string, TrackedVehicle>& tracked,
                        const vehicle::State& av, const AvDiagnostics& diagnostics, std::vector<VehicleRecord>& rows) {
  for (const auto& [id, o] : snap.vehicles) {
    VehicleRecord r;
    r.time_s = snap.time_s;
    r.vehicle_id = id;
    r.role = tracked.at(id).role;
    r.x_m = o.x_m;
    r.y_m = o.y_m;
    r.heading_rad = o.heading_rad;
    r.lane_index = o.lane_index;
    r.length_m = o.length_m;
    r.width_m = o.width_m;
    r.ax_mps2 = o.accel_mps2;
    const auto last = last_heading_rad_.find(id);
    if (plant_av_ && id == kEgoId) {
      r.vx_mps = av.vx_mps;
      r.vy_mps = av.vy_mps;
      r.yaw_rate_radps = av.yaw_rate_radps;
    } else {
      r.vx_mps = o.speed_mps;
      r.yaw_rate_radps =
          last != last_heading_rad_.end() ? std::remainder(o.heading_rad - last->second, 2.0 * M_PI) / step_s_ : 0.0;
    }
    if (r.role == Role::kAv) {
      r.selected_candidate = diagnostics.selected_candidate;
      r.feasible_candidates = diagnostics.feasible_candidates;
      r.mpc_status = diagnostics.mpc_status;
      r.mpc_iterations = diagnostics.mpc_iterations;
      r.candidates = diagnostics.candidates;
      r.closeness = diagnostics.closeness;
      r.rejected_side_slip = diagnostics.rejections.side_slip;
      r.rejected_off_road = diagnostics.rejections.off_road;
      r.rejected_safety_distance = diagnostics.rejections.safety_distance;
      r.rejected_no_prediction = diagnostics.rejections.no_prediction;
      r.planner_status = diagnostics.planner_status;
      r.tracking_error_m = diagnostics.tracking_error_m;
      r.prediction_fallbacks = diagnostics.replanned ? diagnostics.prediction_fallbacks : -1;
    }
    last_heading_rad_[id] = o.heading_rad;
    rows.push_back(r);
  }
}

void CollisionMonitor::record(const std::string& a, const std::string& b, double time_s, bool by_boxes,
                              EpisodeResult& result) {
  const auto [first, second] = std::minmax(a, b);
  const auto [it, inserted] = index_.emplace(std::make_pair(first, second), result.collisions.size());
  if (inserted) {
    result.collisions.push_back({time_s, first, second, false, false});
  }
  CollisionEvent& event = result.collisions[it->second];
  (by_boxes ? event.seen_by_boxes : event.seen_by_sumo) = true;
}

void CollisionMonitor::check(const Snapshot& snap, const std::vector<std::pair<std::string, std::string>>& sumo_pairs,
                             EpisodeResult& result) {
  std::vector<std::pair<std::string, OrientedBox>> boxes;
  boxes.reserve(snap.vehicles.size());
  for (const auto& [id, o] : snap.vehicles) {
    boxes.push_back({id, {o.x_m, o.y_m, o.heading_rad, o.length_m, o.width_m}});
  }
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    for (std::size_t j = i + 1; j < boxes.size(); ++j) {
      const OrientedBox& a = boxes[i].second;
      const OrientedBox& b = boxes[j].second;
      const bool pair_is_encounter = (boxes[i].first == kEgoId && boxes[j].first == kTargetId) ||
                                     (boxes[i].first == kTargetId && boxes[j].first == kEgoId);
      if (pair_is_encounter) {
        result.min_distance_m = std::min(result.min_distance_m, box_distance_m(a, b));
      }
      // Boxes whose circumscribed circles are apart cannot overlap: skip the exact test.
      const double reach = 0.5 * (std::hypot(a.length_m, a.width_m) + std::hypot(b.length_m, b.width_m));
      if (std::abs(a.x_m - b.x_m) > reach || std::abs(a.y_m - b.y_m) > reach) {
        continue;
      }
      if (boxes_overlap(a, b)) {
        record(boxes[i].first, boxes[j].first, snap.time_s, true, result);
      }
    }
  }
  for (const auto& [collider, victim] : sumo_pairs) {
    record(collider, victim, snap.time_s, false, result);
  }
}

void update_lane_change_progress(const Snapshot& snap, const EpisodeSpec& spec, const RoadGeometry& road,
                                 EpisodeResult& result) {
  const OtherVehicle& target = snap.target();
  const OtherVehicle& ego = snap.ego();
  if (!result.target_lane_change_done && target.lane_index == spec.target_target_lane) {
    result.target_lane_change_done = true;
    result.target_lane_change_time_s = snap.time_s;
  }
  // The ego's target lane as given where the encounter starts, followed by its centre offset along the road.
  const double target_centre_d_m = road.lane(spec.ego_start_s_m, spec.ego_target_lane).centre_d_m;
  if (!result.ego_lane_change_done && ego.lane_index == road.lane_at(ego.frenet.s_m, target_centre_d_m) &&
      std::abs(ego.frenet.d_m - target_centre_d_m) < 0.5) {
    result.ego_lane_change_done = true;
    result.ego_lane_change_time_s = snap.time_s;
  }
}

}  // namespace iaplan::sim
