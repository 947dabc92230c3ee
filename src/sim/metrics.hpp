#pragma once
// The experiment's per-episode metrics of the AV (private to sim/; definitions in docs/experiments.md).

#include "iaplan/sim/episode.hpp"
#include "sim/sumo_world.hpp"

#include <set>
#include <string>

namespace iaplan::sim {

class MetricsObserver {
 public:
  MetricsObserver(const MetricsConfig& config, const RoadGeometry& road, double step_s)
      : config_(config), road_(road), step_s_(step_s) {}
  /// One step: the snapshot, the AV's row just logged, and the policy's diagnostics that produced it.
  void observe(const Snapshot& snap, const VehicleRecord& av, const AvDiagnostics& diagnostics);
  /// Completes the metrics (means, lane-change timing) into result.metrics.
  void finish(const EpisodeSpec& spec, EpisodeResult& result) const;

 private:
  const MetricsConfig& config_;
  const RoadGeometry& road_;
  double step_s_;
  EpisodeMetrics m_;
  std::set<std::string> colliding_;  // vehicles whose first contact with the AV was classified
  bool have_last_ = false;
  double last_course_rad_ = 0.0;
  double last_vy_mps_ = 0.0;
  double last_lat_accel_mps2_ = 0.0;
  bool have_accel_ = false;
  int steps_ = 0;
  double heading_rate_sq_sum_ = 0.0;
  double tracking_sq_sum_ = 0.0;
  int tracking_samples_ = 0;
  double lane_change_done_s_ = -1.0;
};

}  // namespace iaplan::sim
