#pragma once
// Configuration of the co-simulation: scenario, encounter randomisation, HDV drivers, background traffic,
// the AV response profile and the scripted AV policy. Every field has a default; configs/*.yaml override.

#include "iaplan/config/reader.hpp"
#include "iaplan/vehicle/bicycle.hpp"

#include <string>

namespace iaplan::sim {

/// A closed range [min, max] an episode samples uniformly from.
struct Interval {
  double min = 0.0;
  double max = 0.0;
};

struct ScenarioConfig {
  std::string sumocfg;            ///< path of the .sumocfg (relative paths: relative to the config file)
  std::string route_id = "main";  ///< route the vehicles drive; the first route of the scenario if absent
  double duration_s = 20.0;       ///< simulated time per episode
  double step_length_s = 0.1;     ///< SUMO step (DESIGN.md §3)
  bool fcd_output = false;        ///< also write SUMO's FCD output per episode (OUT/fcd/<episode>.xml)
};

/// Per-episode randomisation ranges of the HDVs' SUMO driver parameters (Krauss + LC2013).
struct DriverConfig {
  Interval speed_factor{0.95, 1.10};
  Interval sigma{0.1, 0.5};
  Interval tau_s{0.8, 1.6};
  Interval accel_mps2{2.0, 3.0};
  Interval decel_mps2{4.0, 5.5};
  Interval lc_assertive{0.8, 1.5};
  Interval lc_cooperative{0.5, 1.0};
  Interval lane_change_duration_s{2.5, 4.0};  ///< SUMO's --lanechange.duration (per episode, all HDVs)
  /// SUMO's car-following model of every HDV (--default.carfollowmodel): "Krauss" reacts to its leader's state
  /// of the current step; "EIDM" (the extended IDM) acts at action points up to 0.5 s apart (its reaction time,
  /// treaction, reaction_s) and estimates its leader's gap and speed with errors. sigma is Krauss's dawdling only.
  std::string car_following_model = "Krauss";
  /// EIDM only: each HDV's reaction time (EIDM's treaction, the longest interval between its action points),
  /// drawn per vehicle; Krauss has none and ignores it.
  Interval reaction_s{0.5, 0.5};
};

/// Further decisions of the ego after its first lane-change decision, at random times inside the episode, so
/// that windows of the data sets see the ego decide inside their future (DESIGN.md §4, "interaction the
/// predictor can learn"). A decision is a lane change to an adjacent lane or a speed change (an acceleration
/// held for a while). Applies to a SUMO-driven ego (hdv_hdv, sumo_driver) and to the AV's policy (as a new
/// target lane or a change of its desired speed).
struct EgoActionConfig {
  double rate_per_s = 0.0;               ///< expected decisions per second after the first (0: none)
  double lane_change_probability = 0.4;  ///< a decision is a lane change; otherwise a speed change
  Interval accel_mps2{0.5, 2.0};         ///< magnitude of a speed change's acceleration (either sign)
  Interval duration_s{1.0, 3.0};         ///< how long it is held
  double min_gap_s = 1.5;                ///< at least this long between two decisions
};

/// How the target HDV answers the ego moving towards its lane ahead of it or alongside (a cut-in): it yields
/// (opens a gap, SUMO's openGap), contests (accelerates to close the gap, less cooperative), or leaves it to
/// SUMO's own models. Drawn once per episode.
struct TargetResponseConfig {
  double yield_probability = 0.0;
  double contest_probability = 0.0;
  double range_m = 30.0;                  ///< the ego counts when it is at most this far ahead (arc length)
  double lateral_speed_mps = 0.25;        ///< the ego's lateral speed towards the lane that counts as a cut-in
  Interval reaction_s{0.3, 1.0};          ///< delay between the cut-in's start and the response
  Interval duration_s{2.0, 4.0};          ///< how long the response lasts
  Interval yield_headway_s{2.0, 3.0};     ///< time headway the yielding HDV opens to the ego
  Interval contest_accel_mps2{1.0, 2.5};  ///< acceleration of the contesting HDV
  double contest_tau_factor = 0.7;        ///< the contesting HDV's headway is multiplied by this (lcCooperative 0)
};

/// kind lane_end (a forced merge, DESIGN.md §15): the ego starts in the road's first lane that ends, this far
/// before its end, and must change into the lane beside it that continues; the target HDV and a platoon of
/// HDVs drive in that lane, each answering the ego's cut-in by its own drawn response (av_response.
/// target_response in av_hdv mode).
struct LaneEndConfig {
  Interval distance_m{100.0, 250.0};    ///< from the ego's start to the end of its lane
  Interval platoon_vehicles{4.0, 8.0};  ///< HDVs in the target lane besides the target (rounded down), half ahead
  Interval time_gap_s{1.0, 3.0};        ///< time gap from each platoon HDV's front to the rear of the one ahead
};

/// The lane-exchange encounter (DESIGN.md §4).
struct EncounterConfig {
  std::string mode = "av_hdv";  ///< av_hdv (AV + target HDV) or hdv_hdv (two HDVs, one labelled ego)
  /// av_hdv: who drives the AV. plant: the policy through our bicycle plant; sumo: SUMO's own car-following
  /// and lane-change models with the ego's sampled driver, asked to change lanes like an HDV (the
  /// `sumo_driver` reference of the experiments).
  std::string av_driver = "plant";
  std::string kind = "random";  ///< swap, merge, random, or lane_end (a forced merge: LaneEndConfig)
  /// Share of "follow" encounters (the target behind the ego in its lane; for the teacher's data): drawn on
  /// top of kind.
  double follow_probability = 0.0;
  /// follow: the target's time headway behind the ego beyond its own desired headway tau (SUMO inserts a
  /// vehicle only at a safe gap)
  Interval follow_headway_s{0.3, 1.2};
  Interval follow_speed_ratio{0.95, 1.05};  ///< follow: the target's initial speed over the ego's
  /// follow: the chance that the ego's first decision is a lane change out of the target's lane (a cut-out);
  /// otherwise the ego stays ahead of the target and only its later decisions act on it
  double follow_cut_out_probability = 1.0;
  /// Share of "cut-in" encounters among the episodes that are not follow encounters (own random stream): the
  /// ego starts ahead of the target in the adjacent lane and its first decision, at ego_trigger_s, is a lane
  /// change into the target's lane; the target keeps its lane and answers by car following and its
  /// target_response. For the teacher's data.
  double cut_in_probability = 0.0;
  Interval cut_in_gap_m{2.0, 25.0};        ///< cut-in: bumper-to-bumper gap from the target ahead to the ego
  Interval cut_in_speed_ratio{0.95, 1.1};  ///< cut-in: the target's initial speed over the ego's
  /// The target starts at its own desired speed (its driver's speed factor × the lane's limit) instead of
  /// speed_factor × the limit, so that its future is cruising unless something makes it change; in a cut-in
  /// the ego's initial speed is then the target's over cut_in_speed_ratio. Follow encounters keep
  /// follow_speed_ratio.
  bool target_starts_at_desired_speed = false;
  double merge_probability = 0.5;            ///< with kind random: chance of a merge (needs >= 3 lanes)
  Interval start_s_m{80.0, 120.0};           ///< ego's initial arc length along the route
  Interval gap_m{-20.0, 20.0};               ///< target's initial arc length minus the ego's
  Interval speed_factor{0.75, 0.95};         ///< initial speeds as a fraction of the lane speed limit
  Interval ego_trigger_s{3.0, 5.0};          ///< when the ego (AV) wants to change lanes
  Interval target_trigger_s{3.0, 5.0};       ///< when the target HDV is told to change lanes
  double lane_change_request_s = 10.0;       ///< how long SUMO holds the target's lane-change request
  double ego_lane_change_probability = 1.0;  ///< the ego's first decision is a lane change (else it keeps its lane)
  EgoActionConfig ego_actions;
  LaneEndConfig lane_end;
  /// The target's answer to a cut-in by an HDV ego (hdv_hdv): yields 35 %, contests 25 %.
  TargetResponseConfig target_response{0.35, 0.25};
};

/// Random speed changes of the HDVs around the encounter (every HDV but the ego and the target: background
/// vehicles and a lane_end platoon), the disturbances that travel upstream through dense traffic as
/// stop-and-go waves: each HDV, from t = 0, at exponential intervals (at least min_gap_s apart), brakes (with
/// brake_probability) or accelerates at a drawn rate held for a drawn time (SUMO setAcceleration, which keeps
/// the safe speed to the leader), then returns to its own car following. The target's future then follows
/// its neighbours' disturbances, which only a model that sees them can predict. Its own random stream.
struct SpeedChangeConfig {
  double rate_per_s = 0.0;         ///< expected changes per second per HDV (0: none)
  Interval accel_mps2{1.0, 3.0};   ///< magnitude of the held acceleration
  Interval duration_s{1.0, 3.0};   ///< how long it is held
  double min_gap_s = 1.5;          ///< at least this long between two changes of one HDV
  double brake_probability = 0.5;  ///< a change is a braking one; otherwise an acceleration
};

struct BackgroundConfig {
  int vehicles = 0;                 ///< background HDVs per episode
  double min_spacing_m = 25.0;      ///< between any two vehicles at insertion
  double clear_zone_m = 30.0;       ///< kept free around the ego and target at insertion
  double span_m = 300.0;            ///< background vehicles are placed within ±span of the ego
  SpeedChangeConfig speed_changes;  ///< of every HDV but the ego and the target (a lane_end platoon too)
};

/// Parameter changes applied to an HDV while the AV is its leader, its follower, or its target-lane
/// neighbour (DESIGN.md §4). Factors multiply the HDV's own sampled value; `min_gap_extra_m` adds.
struct ResponseChange {
  double tau_factor = 1.0;
  double min_gap_extra_m = 0.0;
  double lc_assertive_factor = 1.0;
  double lc_cooperative_factor = 1.0;
};

struct AvResponseProfile {
  bool enabled = true;
  double range_m = 60.0;  ///< the AV counts as leader/follower/neighbour within this distance (arc length)
  ResponseChange leader{1.4, 1.5, 1.0, 1.0};     ///< AV ahead in the HDV's lane: more headway
  ResponseChange follower{1.0, 0.0, 1.2, 1.0};   ///< AV behind in the HDV's lane
  ResponseChange neighbour{1.0, 0.0, 0.7, 0.6};  ///< AV in the lane the HDV wants: less assertive, less cooperative
  /// The target's answer to a cut-in by the AV (av_hdv): yields 25 %, contests 40 % (docs/scenario.md).
  TargetResponseConfig target_response{0.25, 0.4};
};

/// The scripted AV policy: a quintic lane change at a configured speed, tracked through the plant.
struct ScriptedPolicyConfig {
  double lane_change_time_s = 4.5;   ///< duration of the quintic lateral move
  double target_speed_factor = 1.0;  ///< cruise speed as a fraction of the AV's initial speed
  double speed_gain_1ps = 0.8;       ///< longitudinal feedback gain [1/s]
  double heading_gain_1ps = 2.5;     ///< heading feedback gain [1/s]
  double lateral_gain_1ps = 0.6;     ///< lateral-offset feedback gain [1/s]
};

/// Thresholds of the episode metrics.
struct MetricsConfig {
  double safe_distance_m = 1.0;  ///< S_saf: box clearance below which a step is a safety violation
  /// In-lane rule of the at-fault test: the AV is rear-ended "in its lane" when its lateral speed is below
  /// this [m/s].
  double in_lane_lateral_speed_mps = 0.5;
  double ttc_cap_s = 100.0;  ///< TTC reported when nothing ever closes in [s]
};

struct SimConfig {
  ScenarioConfig scenario;
  EncounterConfig encounter;
  DriverConfig driver;
  BackgroundConfig background;
  AvResponseProfile av_response;
  ScriptedPolicyConfig scripted_policy;
  vehicle::VehicleParams vehicle;
  MetricsConfig metrics;        ///< safe_distance_m is the planner's S_saf (set by the application)
  unsigned long long seed = 1;  ///< run seed; episode seeds derive from (seed, episode index)
};

/// Reads the sections `scenario`, `encounter`, `driver`, `background`, `av_response`, `scripted_policy`,
/// `vehicle` and the key `seed`. Relative scenario paths are resolved against `config_dir`.
void load(config::Section root, SimConfig& config, const std::string& config_dir);

}  // namespace iaplan::sim
