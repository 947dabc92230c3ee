#pragma once
// One lane-exchange encounter in SUMO (DESIGN.md §4): randomised from (run seed, episode index), stepped by
// our driver with the AV's motion from our plant, logged row by row. SUMO itself stays in src/sim/.

#include "iaplan/common/episode_log.hpp"
#include "iaplan/common/road.hpp"
#include "iaplan/sim/policy.hpp"
#include "iaplan/sim/sim_config.hpp"

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace iaplan::sim {

/// Everything random about one episode, drawn from the config by sample_episode().
struct EpisodeSpec {
  int index = 0;
  std::string name;  ///< "ep000042"
  std::uint32_t sumo_seed = 0;
  std::string kind;  ///< swap, merge, follow or cut_in
  int ego_lane = 0;
  int ego_target_lane = 0;
  int target_lane = 0;
  int target_target_lane = 0;
  double ego_start_s_m = 0.0;
  double target_start_s_m = 0.0;
  double ego_speed_mps = 0.0;
  double target_speed_mps = 0.0;
  double ego_trigger_s = 0.0;
  double target_trigger_s = 0.0;
  double lane_change_duration_s = 3.0;
  struct Driver {
    double speed_factor = 1.0, sigma = 0.5, tau_s = 1.0, accel_mps2 = 2.6, decel_mps2 = 4.5;
    double lc_assertive = 1.0, lc_cooperative = 1.0;
    double reaction_s = 0.5;  ///< EIDM's treaction (DriverConfig::reaction_s); unused with Krauss
  };
  Driver ego_driver;  ///< used in hdv_hdv mode
  Driver target_driver;
  /// The target's (or a platoon HDV's) answer to a cut-in by the ego (TargetResponseConfig).
  struct TargetResponse {
    enum class Kind { kNone, kYield, kContest } kind = Kind::kNone;
    double reaction_s = 0.0;
    double duration_s = 0.0;
    double yield_headway_s = 0.0;
    double contest_accel_mps2 = 0.0;
  };
  struct Background {
    std::string id;
    int lane = 0;
    double start_s_m = 0.0;
    double speed_mps = 0.0;
    Driver driver;
    TargetResponse response;  ///< lane_end platoon HDVs answer a cut-in like the target; others never
    /// Held accelerations (background.speed_changes), in time order.
    struct SpeedChange {
      double time_s = 0.0;
      double accel_mps2 = 0.0;  ///< negative: braking
      double duration_s = 0.0;
    };
    std::vector<SpeedChange> speed_changes;
  };
  std::vector<Background> background;
  double lane_end_s_m = -1.0;    ///< lane_end: arc length where the ego's lane ends (−1: other kinds)
  bool ego_changes_lane = true;  ///< the ego's first decision (at ego_trigger_s) is the lane change
  /// The ego's later decisions (EgoActionConfig), in time order.
  struct EgoAction {
    double time_s = 0.0;
    bool lane_change = false;  ///< else a speed change
    int direction = 1;         ///< lane change: +1 to the left, −1 to the right (the other way at a road edge)
    double accel_mps2 = 0.0;   ///< speed change: held for duration_s
    double duration_s = 0.0;
  };
  std::vector<EgoAction> ego_actions;
  TargetResponse target_response;
};

/// A pair of vehicles whose boxes overlapped, first seen at `time_s`.
struct CollisionEvent {
  double time_s = 0.0;
  std::string first;
  std::string second;
  bool seen_by_sumo = false;   ///< SUMO's collision list reported the same pair
  bool seen_by_boxes = false;  ///< our oriented-box test found the overlap
};

/// Hard braking: 3 m/s² (about 0.3 g), the usual threshold of naturalistic-driving studies for a hard-braking
/// event; SUMO's passenger cars brake at up to 4.5 m/s² by default.
inline constexpr double kHardBraking_mps2 = 3.0;

/// What an experiment measures of the AV in one episode (docs/experiments.md defines each).
struct EpisodeMetrics {
  bool crash = false;               ///< a collision or a road departure (the headline safety rate)
  bool collision = false;           ///< the AV's box overlapped another vehicle's
  bool at_fault_collision = false;  ///< ... and the AV was not rear-ended in its own lane (nuPlan's rule)
  bool safety_violation = false;    ///< box clearance to some vehicle below safe_distance_m at some step
  /// The AV's centre left the drivable area (no lane of the road at its position): the episode ends there.
  bool road_departure = false;
  double road_departure_time_s = std::numeric_limits<double>::quiet_NaN();  ///< when (NaN: none)
  double road_departure_x_m = std::numeric_limits<double>::quiet_NaN();     ///< where (world frame, centre)
  double road_departure_y_m = std::numeric_limits<double>::quiet_NaN();
  double road_departure_d_m = std::numeric_limits<double>::quiet_NaN();  ///< lateral offset from the reference line
  /// Smallest distance from the AV's box to the road's edge over the episode (negative: a corner beyond it).
  double min_road_edge_margin_m = 1e9;
  double min_distance_m = 1e9;    ///< smallest AV box clearance to any vehicle
  double min_ttc_s = 1e9;         ///< smallest time to collision with a laterally overlapping vehicle
  double max_abs_beta_rad = 0.0;  ///< side slip atan2(vy, vx)
  double max_abs_yaw_rate_radps = 0.0;
  double comfort_heading_rate_sq = 0.0;  ///< mean squared course-angle rate [rad²/s²]
  double max_abs_lat_accel_mps2 = 0.0;   ///< body-frame lateral acceleration v̇y + vx γ
  double max_abs_lat_jerk_mps3 = 0.0;
  double rms_tracking_error_m = std::numeric_limits<double>::quiet_NaN();  ///< NaN without a reference
  bool lane_change_completed = false;
  double lane_change_time_s = std::numeric_limits<double>::quiet_NaN();      ///< from the request to the lane centre
  double lane_change_distance_m = std::numeric_limits<double>::quiet_NaN();  ///< road travelled meanwhile
  /// The lane change done without a crash (in a lane_end encounter: the merge before the lane's end).
  bool merge_success = false;
  /// The AV stood still (below 0.5 m/s) after its lane-change request, or never completed the lane change
  /// (and did not crash): waiting for a gap that did not come, or stuck at the lane's end.
  bool frozen = false;
  /// Lateral manoeuvres towards the target lane begun (a quarter of the way) and given up (back within a tenth
  /// of the way of the original lane's centre).
  int aborted_manoeuvres = 0;
  /// The largest deceleration of an HDV whose nearest leader in its lane was the AV [m/s², positive].
  double max_imposed_decel_mps2 = 0.0;
  /// max_imposed_decel_mps2 reached kHardBraking_mps2: the AV made an HDV behind it brake hard.
  bool imposed_hard_braking = false;
  double mean_speed_mps = 0.0;  ///< the AV's mean speed (progress)
  int mpc_fallbacks = 0;        ///< steps whose command came from the MPC's fallback
  /// Soft constraints the MPC's screening left out and its commanded sequence violates (summed over steps)
  int mpc_unchecked_constraints = 0;
  int mpc_iterations = 0;          ///< solver iterations over the episode (deterministic: no wall clock decides)
  int planner_fallbacks = 0;       ///< planning cycles that ended in the braking fallback
  int prediction_fallbacks = 0;    ///< HDV predictions replaced by constant velocity (summed over cycles)
  int hdvs_beyond_perception = 0;  ///< HDVs left out of planning cycles as beyond the perception range (summed)
};

/// Wall times of one episode: measured for reports, never read by the simulation (DESIGN.md §14). They go
/// to their own files (timing/), which checksums, resume and determinism checks leave out.
struct EpisodeTiming {
  double wall_s = 0.0;       ///< the whole episode, SUMO load to close
  double policy_s = 0.0;     ///< inside the AV policy's step()
  int mpc_solves = 0;        ///< steps with an MPC solve
  double mpc_solve_s = 0.0;  ///< summed MPC solve time
  double mpc_max_solve_s = 0.0;
};

enum class EpisodeStatus { kOk, kFailed };

struct EpisodeResult {
  EpisodeStatus status = EpisodeStatus::kOk;
  std::string reason;  ///< why it failed (empty when ok)
  EpisodeSpec spec;
  RoadGeometry road;
  std::vector<VehicleRecord> rows;
  std::vector<CollisionEvent> collisions;
  double min_distance_m = 1e9;     ///< smallest ego–target box distance
  double max_av_pose_error_m = 0;  ///< SUMO's reported AV centre vs the plant's, after the step (av_hdv)
  bool ego_lane_change_done = false;
  double ego_lane_change_time_s = -1.0;  ///< when the ego first reached its target lane's centre
  bool target_lane_change_done = false;
  double target_lane_change_time_s = -1.0;  ///< when the target first reached its target lane
  int fallbacks = 0;                        ///< policy steps that used a fallback
  double simulated_s = 0.0;
  /// The AV left the road (av_hdv with the plant): when and where; the episode ended at that step.
  struct RoadDeparture {
    bool happened = false;
    double time_s = 0.0;
    double x_m = 0.0;
    double y_m = 0.0;
    Frenet frenet;
  } road_departure;
  EpisodeMetrics metrics;  ///< av_hdv mode
  EpisodeTiming timing;
  /// What the policy predicted for the nearest HDV at each replanning instant (time, record).
  std::vector<std::pair<double, PredictionRecord>> predictions;
};

using PolicyFactory = std::function<std::unique_ptr<AvPolicy>()>;

/// Draws the episode's randomisation from the config, deterministically from (config.seed, index).
/// `road` is the scenario's road (lane count and speed limits bound the choices).
EpisodeSpec sample_episode(const SimConfig& config, const RoadGeometry& road, int index);

/// Runs one episode in SUMO. Never throws for a SUMO error inside the episode: the result is kFailed with
/// the reason. Throws InputError for a scenario that cannot be loaded at all. `fcd_path` empty: no FCD.
/// `policy` may be null in hdv_hdv mode; in av_hdv mode null means the scripted policy.
EpisodeResult run_episode(const SimConfig& config, int index, AvPolicy* policy, const std::string& fcd_path = "");

/// The scenario's road geometry (loads SUMO once; cached per scenario path in this process).
RoadGeometry load_road(const SimConfig& config);

/// Benchmark baseline: the same episode's SUMO load, insertion and lane-change requests in hdv_hdv mode,
/// stepped for the episode's duration with no observation, logging or checks. Returns the steps taken.
int run_bare_episode(const SimConfig& config, int index);

/// A SUMO route file that inserts the episode's vehicles (route, lanes, positions, speeds and each
/// driver's parameters) at t = 0, for running the same start in plain `sumo` or sumo-gui. No lane-change
/// triggers (those need TraCI).
std::string episode_routes_xml(const SimConfig& config, int index);

/// SUMO's version string, e.g. "1.15.0".
std::string sumo_version();

}  // namespace iaplan::sim
