#include "sim/scenario_control.hpp"

#include <cmath>
#include <cstdlib>

namespace iaplan::sim {

void EncounterTriggers::fire(const Snapshot& snap, const EpisodeResult& progress, SumoWorld& world) {
  const double t = snap.time_s;
  if (t >= spec_.target_trigger_s && !progress.target_lane_change_done &&
      (!target_requested_ || t >= target_request_until_s_)) {
    world.request_lane_change(kTargetId, spec_.target_target_lane, config_.lane_change_request_s);
    target_requested_ = true;
    target_request_until_s_ = t + config_.lane_change_request_s;
  }
  if (ego_driven_by_sumo_ && t >= spec_.ego_trigger_s && !progress.ego_lane_change_done &&
      (!ego_requested_ || t >= ego_request_until_s_)) {
    world.request_lane_change(kEgoId, spec_.ego_target_lane, config_.lane_change_request_s);
    ego_requested_ = true;
    ego_request_until_s_ = t + config_.lane_change_request_s;
  }
}

void apply_response_profile(const AvResponseProfile& profile, const Snapshot& snap, const EpisodeSpec& spec,
                            bool target_wants_lane, SumoWorld& world) {
  if (!profile.enabled) {
    return;
  }
  const OtherVehicle& av = snap.ego();
  for (auto& [id, tracked] : world.vehicles()) {
    const auto seen = snap.vehicles.find(id);
    if (tracked.role == Role::kAv || seen == snap.vehicles.end()) {
      continue;
    }
    const OtherVehicle& h = seen->second;
    const double ds = av.frenet.s_m - h.frenet.s_m;
    AvRelation relation = AvRelation::kNone;
    if (std::abs(ds) <= profile.range_m) {
      const int wanted_lane = (id == kTargetId && target_wants_lane) ? spec.target_target_lane : -100;
      if (av.lane_index == h.lane_index) {
        relation = ds > 0.0 ? AvRelation::kLeader : AvRelation::kFollower;
      } else if (av.lane_index == wanted_lane || (id != kTargetId && std::abs(av.lane_index - h.lane_index) == 1)) {
        relation = AvRelation::kNeighbour;
      }
    }
    world.set_relation(id, relation, profile);
  }
}

}  // namespace iaplan::sim
