#pragma once
// Counterfactual (what-if) evaluation of HDV predictors against SUMO re-simulation (DESIGN.md §12, issue 8).
// One scene is one av_hdv episode of the config, branched at one instant t_b:
//   1. the reference run: the episode with the config's AV policy, recording the AV's command at every step;
//   2. the candidate set at t_b: the planner's own generator (plan::plan_cycle's candidates: lane keeping and
//      lane changes over the speed grid and start delays, the braking fallback), from the AV's state at t_b;
//   3. one branch per candidate: the same episode (same seed) replayed with the recorded commands up to t_b,
//      then the AV tracking the candidate through the same plant and moveToXY path; SUMO's target HDV
//      responds as it would to any AV motion. The replay is exact because the episode is a deterministic
//      function of (config, seed, index, AV commands); every branch checks that its state at t_b equals the
//      reference's.
//   4. scoring: each predictor is asked the planner's what-if question at t_b (the scene at t_b, all candidate
//      paths in one batch) and compared with the target's true response on each branch.
// Everything is in the predictor frame at t_b (origin at the AV's arc length then, s along the road, d from the
// reference line). No SUMO here: episodes run through sim's public API.

#include "iaplan/common/episode_log.hpp"
#include "iaplan/common/prediction.hpp"
#include "iaplan/plan/planner.hpp"
#include "iaplan/sim/episode.hpp"
#include "iaplan/sim/policy.hpp"

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace iaplan::pipeline {

/// Gains of the feedback that makes the plant follow a candidate after t_b (longitudinal: acceleration
/// feedforward plus PD on arc length and speed; lateral: lateral-velocity feedforward plus P on the offset,
/// turned into a course command, yaw-rate feedforward from the path curvature, P on the course).
struct PlanTrackerGains {
  double position_1ps2 = 2.25;  ///< [1/s²] arc-length error → acceleration
  double speed_1ps = 3.0;       ///< [1/s] speed error → acceleration
  double lateral_1ps = 1.5;     ///< [1/s] lateral-offset error → lateral velocity
  double heading_1ps = 4.0;     ///< [1/s] course error → yaw rate
};

struct CounterfactualOptions {
  /// The branching instant: the ego's lane-change request (EpisodeSpec::ego_trigger_s) plus this [s], on
  /// the simulation's step grid (the first step at or after it).
  double branch_delay_s = 0.0;
  PlanTrackerGains tracker;
};

/// The AV's commands of a run, by step number (time_s / step_s rounded).
using CommandLog = std::map<long, vehicle::Input>;

/// What one run shows from t_b on, in the predictor frame at t_b.
struct BranchOutcome {
  bool ok = false;
  std::string reason;                  ///< why not ok (SUMO error, target gone before the horizon ended, diverged)
  PredictionScene scene;               ///< the AV–target scene at t_b (what the planner's what-if query sees)
  double origin_s_m = 0.0;             ///< the AV's arc length at t_b (the frame's origin)
  PredictedPath target_future;         ///< the target's true positions at t_b + 0.2 … 5.0 s
  PlanPath av_future;                  ///< the AV's own positions at the same instants
  double target_min_speed_mps = 0.0;   ///< over t_b … t_b + 5 s, SUMO's speed (0.1 s steps)
  double target_max_decel_mps2 = 0.0;  ///< largest deceleration (−acceleration) in that window, ≥ 0
  double target_mean_speed_mps = 0.0;
  bool target_changed_lane = false;    ///< its lane at t_b + 5 s differs from the one at t_b
  double min_centre_distance_m = 0.0;  ///< smallest AV–target centre distance in the window
  bool collision = false;              ///< a box overlap involving the AV in the window
  double av_tracking_rms_m = 0.0;      ///< RMS distance of the AV from the tracked candidate (0: not tracking)
  sim::EpisodeResult episode;          ///< the run itself (rows, collisions, ...)
  vehicle::State av_at_branch;         ///< the plant state at t_b (the replay check compares it)
};

/// The candidate the AV follows after t_b; empty: the recorded commands (the motion actually driven).
struct BranchPlan {
  std::string kind;         ///< lane_keep, lane_change, braking (plan::to_string) or driven
  std::string description;  ///< e.g. "lane_change dv+2 delay1.0"
  std::optional<plan::Candidate> candidate;
};

/// The branching instant of episode `index` on the step grid [s].
double branch_time_s(const sim::SimConfig& config, int index, const CounterfactualOptions& options);

/// The episode with `policy` (null: the scripted policy), recording its commands; ends at the config's
/// duration. Never throws for a failed episode (outcome not ok).
BranchOutcome run_reference(const sim::SimConfig& config, int index, sim::AvPolicy* policy, double t_branch_s,
                            CommandLog& commands);

/// A replay of the episode: the recorded commands before t_b, then `plan` (a candidate tracked by the
/// tracker, or the recorded commands on). Ends at t_b + 5 s (+ one step). `expected_at_branch`: the plant
/// state the reference had at t_b; a replay that arrives elsewhere is not ok ("diverged").
BranchOutcome run_branch(const sim::SimConfig& config, int index, const CommandLog& commands, double t_branch_s,
                         const BranchPlan& plan, const vehicle::State& expected_at_branch,
                         const CounterfactualOptions& options);

/// The planner's candidate set at t_b from the reference's view then: the generator of plan::plan_cycle with
/// the AV's state from the scene (s = 0, d, ds/dt, dd/dt; longitudinal acceleration: the last recorded
/// command before t_b), its lane's centre, and the neighbouring lane towards the lane the encounter asks the AV
/// for (EpisodeSpec::ego_target_lane). Labels give the nominal speed offset of the planner's grid and the
/// start delay. Precondition: `reference.ok`.
std::vector<BranchPlan> candidate_plans(const BranchOutcome& reference, const CommandLog& commands, double t_branch_s,
                                        double step_s, const plan::PlannerConfig& planner,
                                        const vehicle::VehicleParams& vehicle);

/// One scene: the reference, the candidates and their branches (branches[k] for plans[k]).
struct CounterfactualScene {
  int index = 0;
  bool ok = false;
  std::string reason;
  double t_branch_s = 0.0;
  BranchOutcome reference;
  std::vector<BranchPlan> plans;
  std::vector<BranchOutcome> branches;
};

/// Steps 1–3 of the file comment. Episode rows are dropped from the outcomes unless `keep_rows`.
CounterfactualScene run_scene(const sim::SimConfig& config, int index, sim::AvPolicy* policy,
                              const plan::PlannerConfig& planner, const CounterfactualOptions& options,
                              bool keep_rows = false);

/// Mean and final Euclidean distance between two paths over the 25 horizon points [m].
struct PathDistance {
  double mean_m = 0.0;
  double final_m = 0.0;
};
PathDistance path_distance(const PredictedPath& a, const PredictedPath& b);

/// Step 4 for one predictor: its predicted target paths for every plan of the scene, in one batched what-if
/// call at t_b (the driven plan uses the AV's actual future as its path). `ok` false with the message when the
/// predictor fails or returns the wrong number of paths.
struct ScenePrediction {
  bool ok = false;
  std::string message;
  std::vector<PredictedPath> paths;  ///< paths[k] for plans[k]
};
ScenePrediction predict_scene(const CounterfactualScene& scene, const HdvPredictor& predictor);

}  // namespace iaplan::pipeline
