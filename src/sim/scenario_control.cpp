#include "sim/scenario_control.hpp"

#include <algorithm>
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
  if (ego_driven_by_sumo_ && spec_.ego_changes_lane && t >= spec_.ego_trigger_s && !progress.ego_lane_change_done &&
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
    world.set_relation(id, relation);
  }
}

EgoDecisions::EgoDecisions(const EncounterConfig& config, const EpisodeSpec& spec, const RoadGeometry& road,
                           bool ego_driven_by_sumo)
    : config_(config), spec_(spec), road_(road), sumo_(ego_driven_by_sumo) {}

void EgoDecisions::fire(const Snapshot& snap, SumoWorld& world) {
  // The first decision: the encounter's lane change (requested by EncounterTriggers for a SUMO ego).
  if (!requested_ && spec_.ego_changes_lane && snap.time_s >= spec_.ego_trigger_s) {
    requested_ = true;
    target_lane_ = spec_.ego_target_lane;  // an index where the encounter starts
    target_d_m_ = road_.lane(spec_.ego_start_s_m, target_lane_).centre_d_m;
  }
  const double s_m = snap.ego().frenet.s_m;
  const int lanes = static_cast<int>(road_.lanes_at(s_m).size());
  while (next_ < spec_.ego_actions.size() && snap.time_s >= spec_.ego_actions[next_].time_s) {
    const EpisodeSpec::EgoAction& a = spec_.ego_actions[next_++];
    if (a.lane_change) {
      const int lane = std::max(0, road_.lane_at(s_m, snap.ego().frenet.d_m));
      int target = lane + a.direction;
      if (target < 0 || target >= lanes) {
        target = lane - a.direction;
      }
      if (target < 0 || target >= lanes) {
        continue;
      }
      target_lane_ = target;
      target_d_m_ = road_.lane(s_m, target).centre_d_m;
      requested_ = true;
      if (sumo_) {
        world.request_lane_change(kEgoId, target, config_.lane_change_request_s);
      }
    } else {
      speed_change_mps_ += a.accel_mps2 * a.duration_s;
      if (sumo_) {
        world.hold_acceleration(kEgoId, a.accel_mps2, a.duration_s);
      }
    }
  }
}

int EgoDecisions::target_lane_at(double s_m) const {
  if (target_lane_ < 0) {
    return -1;
  }
  const int here = road_.lane_at(s_m, target_d_m_);
  return here >= 0 ? here : road_.nearest_lane(s_m, target_d_m_);
}

void SpeedChanges::fire(const Snapshot& snap, SumoWorld& world) {
  for (std::size_t i = 0; i < spec_.background.size(); ++i) {
    const auto& b = spec_.background[i];
    while (next_[i] < b.speed_changes.size() && snap.time_s >= b.speed_changes[next_[i]].time_s) {
      const auto& c = b.speed_changes[next_[i]++];
      if (snap.vehicles.count(b.id) != 0) {
        world.hold_acceleration(b.id, c.accel_mps2, c.duration_s);
      }
    }
  }
}

void TargetResponder::update(const Snapshot& snap, SumoWorld& world) {
  using Kind = EpisodeSpec::TargetResponse::Kind;
  const EpisodeSpec::TargetResponse& r = response_;
  if (r.kind == Kind::kNone || snap.vehicles.count(id_) == 0) {
    return;
  }
  const double t = snap.time_s;
  if (ends_at_s_ >= 0.0 && t >= ends_at_s_) {
    ends_at_s_ = -1.0;
    if (r.kind == Kind::kContest) {
      world.set_contesting(id_, false, config_.contest_tau_factor);
    } else if (r.kind == Kind::kYield) {
      world.close_gap(id_);  // the yield lasts its drawn duration, reached gap or not
    }
  }
  if (respond_at_s_ >= 0.0 && t >= respond_at_s_) {
    respond_at_s_ = -1.0;
    ends_at_s_ = t + r.duration_s;
    if (r.kind == Kind::kYield) {
      world.open_gap(id_, kEgoId, r.yield_headway_s, r.duration_s);
    } else {
      world.set_contesting(id_, true, config_.contest_tau_factor);
      world.hold_acceleration(id_, r.contest_accel_mps2, r.duration_s);
    }
  }
  // A cut-in: the ego, ahead within range or alongside and in another lane, moving towards the target's lane.
  const OtherVehicle& ego = snap.ego();
  const OtherVehicle& target = snap.vehicles.at(id_);
  const auto& history = world.vehicle(kEgoId).history;
  constexpr std::size_t kLag = 3;  // lateral speed over 0.3 s
  if (history.size() <= kLag) {
    return;
  }
  const double lateral_speed = (history.back().d_m - history[history.size() - 1 - kLag].d_m) / (0.1 * kLag);
  const double towards = target.frenet.d_m > ego.frenet.d_m ? lateral_speed : -lateral_speed;
  const double ahead = ego.frenet.s_m - target.frenet.s_m;
  const bool cutting_in = ego.lane_index != target.lane_index && towards > config_.lateral_speed_mps &&
                          ahead > -ego.length_m && ahead < config_.range_m;
  if (cutting_in && !cut_in_seen_ && respond_at_s_ < 0.0 && ends_at_s_ < 0.0) {
    cut_in_seen_ = true;
    respond_at_s_ = t + r.reaction_s;
  } else if (!cutting_in && ends_at_s_ < 0.0 && respond_at_s_ < 0.0) {
    cut_in_seen_ = false;  // the next cut-in gets its own answer
  }
}

}  // namespace iaplan::sim
