#pragma once
// Per-step observers of an episode (private to sim/): the log rows, the collision and proximity checks,
// and the lane-change progress. Each reads a Snapshot and writes into the EpisodeResult; none talks to SUMO
// except through the collision list the world hands over.

#include "iaplan/sim/episode.hpp"
#include "sim/sumo_world.hpp"

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace iaplan::sim {

/// One row per vehicle per step (DESIGN.md §10). SUMO-driven vehicles get a yaw rate from the heading
/// change over the step; the AV's rows carry the plant's velocities and the policy's diagnostics.
class EpisodeLog {
 public:
  /// `plant_av`: the ego's rows carry the plant state (else SUMO's, like any vehicle).
  EpisodeLog(double step_s, bool plant_av) : step_s_(step_s), plant_av_(plant_av) {}
  void record(const Snapshot& snap, const std::map<std::string, TrackedVehicle>& tracked, const vehicle::State& av,
              const AvDiagnostics& diagnostics, std::vector<VehicleRecord>& rows);

 private:
  double step_s_;
  bool plant_av_;
  std::map<std::string, double> last_heading_rad_;
};

/// Collisions from our oriented boxes every step, SUMO's collision list as a cross-check; one event per
/// vehicle pair (SUMO repeats its records while boxes overlap), marked by who saw it. Also the smallest
/// ego–target box distance.
class CollisionMonitor {
 public:
  /// `sumo_pairs`: SUMO's (collider, victim) records of this step.
  void check(const Snapshot& snap, const std::vector<std::pair<std::string, std::string>>& sumo_pairs,
             EpisodeResult& result);

 private:
  void record(const std::string& a, const std::string& b, double time_s, bool by_boxes, EpisodeResult& result);
  std::map<std::pair<std::string, std::string>, std::size_t> index_;
};

/// Marks when the target reached its target lane and when the ego reached the centre of its own.
void update_lane_change_progress(const Snapshot& snap, const EpisodeSpec& spec, const RoadGeometry& road,
                                 EpisodeResult& result);

}  // namespace iaplan::sim
