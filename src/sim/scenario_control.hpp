#pragma once
// What the scenario does to the HDVs during an episode (private to sim/): the lane-change triggers of the
// encounter and the AV response profile (DESIGN.md §4).

#include "iaplan/sim/episode.hpp"
#include "sim/sumo_world.hpp"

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

/// The AV response profile: each HDV's relation to the AV (leader, follower, target-lane neighbour) within
/// the profile's range, applied as parameter changes through the world.
void apply_response_profile(const AvResponseProfile& profile, const Snapshot& snap, const EpisodeSpec& spec,
                            bool target_wants_lane, SumoWorld& world);

}  // namespace iaplan::sim
