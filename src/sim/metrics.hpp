#pragma once
// The experiment's per-episode metrics of the AV (private to sim/; definitions in docs/experiments.md).

#include "iaplan/sim/episode.hpp"
#include "sim/sumo_world.hpp"

#include <set>
#include <string>

namespace iaplan::sim {

class MetricsObserver {
 public:
  MetricsObserver(const MetricsConfig& config, const RoadGeometry& road, const EpisodeSpec& spec, double step_s);
  /// One step: the snapshot, the AV's row just logged, and the policy's diagnostics that produced it.
  void observe(const Snapshot& snap, const VehicleRecord& av, const AvDiagnostics& diagnostics);
  /// Completes the metrics (means, lane-change timing) into result.metrics.
  void finish(const EpisodeSpec& spec, EpisodeResult& result) const;

 private:
  void observe_courtesy(const Snapshot& snap);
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
  // Courtesy and progress.
  const EpisodeSpec& spec_;
  double origin_d_m_ = 0.0;  // the centres of the lane the AV starts in and of its target lane
  double target_d_m_ = 0.0;
  bool committed_ = false;  // a manoeuvre towards the target lane is under way
  bool stood_still_ = false;
  double speed_sum_ = 0.0;
  int speed_samples_ = 0;
  std::vector<std::pair<double, double>> s_by_time_;  // (time, AV arc length) of every step
};

}  // namespace iaplan::sim
