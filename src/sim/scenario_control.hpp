#pragma once
// What the scenario does to the HDVs during an episode (private to sim/): the lane-change triggers of the
// encounter and the AV response profile (DESIGN.md §4).

#include "iaplan/sim/episode.hpp"
#include "sim/sumo_world.hpp"

#include <limits>
#include <vector>

namespace iaplan::sim {

/// Lane-change requests at the trigger times, renewed until the change is done: the target HDV always,
/// the ego when SUMO drives it (an HDV, or the sumo_driver AV). SUMO executes a request when it judges it
/// safe.
class EncounterTriggers {
 public:
  EncounterTriggers(const EncounterConfig& config, const EpisodeSpec& spec, bool ego_driven_by_sumo)
      : config_(config), spec_(spec), ego_driven_by_sumo_(ego_driven_by_sumo) {}
  void fire(const Snapshot& snap, const EpisodeResult& progress, SumoWorld& world);
  /// True once the target has been asked to change lanes.
  bool target_requested() const { return target_requested_; }

 private:
  const EncounterConfig& config_;
  const EpisodeSpec& spec_;
  bool ego_driven_by_sumo_;
  bool target_requested_ = false;
  double target_request_until_s_ = 0.0;
  bool ego_requested_ = false;
  double ego_request_until_s_ = 0.0;
};

/// The ego's decisions after the first (EgoActionConfig) and, for the AV, what it is currently asked to do.
/// A SUMO-driven ego gets its lane changes as TraCI requests and its speed changes as held accelerations; the
/// plant-driven AV gets them through its observation (target lane, desired-speed change).
class EgoDecisions {
 public:
  EgoDecisions(const EncounterConfig& config, const EpisodeSpec& spec, const RoadGeometry& road,
               bool ego_driven_by_sumo);
  void fire(const Snapshot& snap, SumoWorld& world);
  /// For the AV's observation: the lane it is asked to reach (−1: none yet), whether a lane change is
  /// requested, and the change of its desired speed so far [m/s].
  int target_lane() const { return target_lane_; }
  /// The asked-for lane as an index at arc length s (the lane nearest its centre where it has ended), and
  /// its centre offset (NaN: none).
  int target_lane_at(double s_m) const;
  double target_lane_centre_d_m() const { return target_d_m_; }
  bool lane_change_requested() const { return requested_; }
  double speed_change_mps() const { return speed_change_mps_; }

 private:
  const EncounterConfig& config_;
  const EpisodeSpec& spec_;
  const RoadGeometry& road_;
  bool sumo_;
  std::size_t next_ = 0;
  int target_lane_ = -1;
  double target_d_m_ = std::numeric_limits<double>::quiet_NaN();
  bool requested_ = false;
  double speed_change_mps_ = 0.0;
};

/// The target's answer to a cut-in by the ego (TargetResponseConfig): when the ego, ahead within range or
/// alongside, moves towards the target's lane, the target yields or contests after its reaction time, for
/// the response's duration. Once per cut-in.
class TargetResponder {
 public:
  /// The answer of vehicle `id` (the target, or a lane_end platoon HDV) with its drawn `response`.
  TargetResponder(const TargetResponseConfig& config, const EpisodeSpec::TargetResponse& response, std::string id)
      : config_(config), response_(response), id_(std::move(id)) {}
  void update(const Snapshot& snap, SumoWorld& world);

 private:
  const TargetResponseConfig& config_;
  EpisodeSpec::TargetResponse response_;
  std::string id_;
  double respond_at_s_ = -1.0;  // scheduled response (−1: none)
  double ends_at_s_ = -1.0;     // response in progress until then
  bool cut_in_seen_ = false;    // this cut-in has been answered or scheduled
};

/// background.speed_changes: each HDV's held accelerations at their drawn times (skipped while the HDV is not
/// in the simulation).
class SpeedChanges {
 public:
  explicit SpeedChanges(const EpisodeSpec& spec) : spec_(spec), next_(spec.background.size(), 0) {}
  void fire(const Snapshot& snap, SumoWorld& world);

 private:
  const EpisodeSpec& spec_;
  std::vector<std::size_t> next_;  // per background HDV: its first change not yet applied
};

/// The AV response profile: each HDV's relation to the AV (leader, follower, target-lane neighbour) within
/// the profile's range, applied as parameter changes through the world.
void apply_response_profile(const AvResponseProfile& profile, const Snapshot& snap, const EpisodeSpec& spec,
                            bool target_wants_lane, SumoWorld& world);

}  // namespace iaplan::sim
