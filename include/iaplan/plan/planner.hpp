#pragma once
// The candidate lane-change planner (paper Section IV-A/B, DESIGN.md §8). One call is one planning cycle:
//   1. generate candidates in the road-aligned frame (quintic lateral × jerk-limited speed profiles,
//      optional start delays, lane keeping, braking fallback);
//   2. predict each HDV's response to every candidate (one batched call for all interactive HDVs);
//   3. check the constraints (side slip, Eq. 9 in the brief's numbering; distance with error ellipse, Eq. 10);
//   4. evaluate the indicators (O_saf, O_sta, O_com), all costs;
//   5. rank the feasible candidates by TOPSIS; fall back to braking when none is feasible (in the lane, current,
//      target or beside, whose braking candidate keeps the largest clearance margin; src/plan/braking.cpp);
//   6. map the chosen candidate to the world frame as the MPC reference.
// Everything before step 6 is in the predictor frame (s along the road from the AV, d left of the reference
// line); only step 6 uses the ReferenceLine.

#include "iaplan/common/prediction.hpp"
#include "iaplan/common/reference_line.hpp"
#include "iaplan/common/road.hpp"
#include "iaplan/plan/trajectory.hpp"
#include "iaplan/vehicle/bicycle.hpp"

#include <array>
#include <string>
#include <vector>

namespace iaplan::config {
class Section;
}

namespace iaplan::plan {

struct PlannerConfig {
  std::vector<double> lane_change_times_s{4.5};                   ///< lateral manoeuvre durations T
  std::vector<double> target_speed_offsets_mps{-4, -2, 0, 2, 4};  ///< speed grid relative to the current speed
  std::vector<double> start_delays_s{0.0, 1.0};                   ///< lane-change start delays
  double max_accel_mps2 = 2.0;                                    ///< a_x,max of the speed profiles (both signs)
  double max_jerk_mps3 = 2.0;                                     ///< G_max of the speed profiles
  /// Braking fallback deceleration: the AV's actuator limit (HDVs brake at up to 5.5); the MPC's braking
  /// fallback (mpc.fallback_decel_mps2) must be the same.
  double braking_decel_mps2 = 6.0;
  double braking_jerk_mps3 = 8.0;  ///< braking fallback jerk
  /// A braking candidate's lateral motion takes at most this share of the time to a standstill (a car cannot
  /// move sideways while stopped), and at least braking_min_lateral_s.
  double braking_lateral_share = 0.7;
  double braking_min_lateral_s = 1.0;
  /// > 0: each lane's braking also comes as a quicker return, its lateral motion in this share of the regular
  /// one's (at least braking_quick_min_lateral_s), whenever the AV is off that lane's centre or moving
  /// sideways; the fallback weighs it by its clearance like the others (an aborted lane change with a faster
  /// car closing in behind in the other lane: docs/results.md, "The scene student's last violation"). 0: off
  /// (the paper's single braking per lane).
  double braking_quick_lateral_share = 0.5;
  /// The quick return's shortest lateral motion: a 1 s return while braking at 6 m/s^2 left the AV turned
  /// off the road's direction, drifting back across its lane (merge episode 717 of the same section).
  double braking_quick_min_lateral_s = 1.5;
  /// Extra clearance margin another lane's braking candidate needs to replace the one that continues the
  /// manoeuvre in progress (else the current lane's).
  double braking_switch_margin_m = 1.0;
  /// Largest angle between the direction of travel and the road that braking into another lane may need.
  double braking_max_escape_heading_rad = 0.1;
  /// Braking into another lane than the one the AV is in must leave every HDV behind in that lane the distance
  /// in which it can stop behind the braking AV (RSS's safe longitudinal distance): v_r rho + v_r^2 / (2 b_r) -
  /// v_AV^2 / (2 braking_decel), with this deceleration b_r [m/s^2] and braking_escape_reaction_s rho. Else it
  /// cuts in front of a driver who cannot answer it, whatever the predictions say (a constant-velocity
  /// prediction has every HDV behind run into the braking AV in any lane; docs/roads.md). 0: off (the paper).
  double braking_escape_follower_decel_mps2 = 4.0;
  double braking_escape_reaction_s = 1.0;  ///< rho of the check above [s]
  /// Below this speed a regular candidate's lateral motion waits until its speed profile reaches it, and lane
  /// keeping that stays slower holds its lateral offset: a car cannot move sideways at a standstill, and a
  /// quintic timed from one demands a curvature no side-slip limit admits (the AV stopped at a lane's end
  /// could otherwise never move again). 0: the paper's time-parametrised candidates at every speed.
  double lateral_start_speed_mps = 1.0;
  double reference_step_s = 0.1;        ///< MPC reference sampling; must divide the predictor step 0.2 s
  double side_slip_coefficient = 0.02;  ///< c in |β| ≤ |atan(c μ g)| (paper: 0.02)
  double safe_distance_m = 1.0;         ///< S_saf: clearance between the vehicle boxes beyond L_ell
  /// false: L_ell = 0 and O_saf uses the predicted centre. true: every prediction must carry its calibrated
  /// error regions (StepUncertainty); one that does not is a failed prediction.
  bool use_uncertainty = true;
  /// The error regions enter the distance constraint (Eq. 10) for the predictions up to this time [s]; later
  /// steps are checked against the prediction plus its mean error with S_saf alone (O_saf keeps the regions
  /// over the whole horizon). 5.0 (the horizon) is the paper's constraint. A 95 % region a few seconds out
  /// spans the HDVs that will change lanes or brake by then; held over the whole horizon it rejects every
  /// plan beside or into dense traffic, although the planner re-plans every 0.2 s with fresh predictions
  /// (docs/results.md, "Forced merge").
  double region_horizon_s = 5.0;
  double zeta_longitudinal_1pm2 = 0.01;  ///< ζ1 of O_saf
  double zeta_lateral_1pm2 = 0.5;        ///< ζ2 of O_saf
  double weight_safety = 0.4;            ///< TOPSIS weight of O_saf
  double weight_stability = 0.2;         ///< TOPSIS weight of O_sta
  double weight_comfort = 0.2;           ///< TOPSIS weight of O_com
  /// TOPSIS weight of our fourth criterion O_eff (not in the paper, whose weights are 0.5/0.25/0.25/0; the
  /// closed loop needs it: docs/experiments.md).
  double weight_efficiency = 0.2;
  /// O_saf below this counts as 0 in the ranking (reported unchanged): vector normalisation would otherwise
  /// give full weight to differences between negligible risks (e.g. 1e-30 vs 1e-20 for a far HDV).
  /// 0 reproduces the paper.
  double safety_negligible = 1e-4;
  /// With target lanes given: rank the feasible lane changes that start earliest by TOPSIS and choose lane
  /// keeping only when no lane change is feasible (lane keeping always has lower O_sta and O_com, so one
  /// ranking over both never changes lanes; and a delayed start always has a lower O_saf over the horizon, so
  /// a receding-horizon ranking over all delays postpones forever). false: one ranking over all regular
  /// candidates (the paper's formulation).
  bool lane_change_priority = true;
};

/// Reads the `planner:` section. Errors (unknown keys, ranges, reference_step_s not dividing 0.2 s, all TOPSIS
/// weights zero, empty grids) are collected in the document.
void load(config::Section section, PlannerConfig& config);

/// One HDV the AV must respect: the predictor's scene for this AV–HDV pair and the HDV's footprint.
struct HdvInput {
  PredictionScene scene;
  double length_m = 4.5;
  double width_m = 1.8;
  /// Predicted by the interactive predictor (within its interaction range); false: by the fallback.
  bool interactive = true;
  std::string id;  ///< for messages
};

/// The predictors of a planning cycle: `interactive` (the learned what-if model) for the HDVs marked
/// interactive, `fallback` (constant velocity) for the others and for any HDV whose interactive prediction
/// failed or was not finite.
struct PlannerPredictors {
  const HdvPredictor& interactive;
  const HdvPredictor& fallback;
};

/// Planner input, in the predictor frame (AV at s = 0 now).
struct PlannerInput {
  RoadState av;                                 ///< AV now: s (normally 0), d, ds/dt, dd/dt
  double av_accel_s_mps2 = 0.0;                 ///< d²s/dt²
  double av_accel_d_mps2 = 0.0;                 ///< d²d/dt²
  double current_lane_centre_d_m = 0.0;         ///< lane-keeping target
  std::vector<double> target_lane_centres_d_m;  ///< lanes the AV may change to (empty: keep lane only)
  /// Further lanes the braking fallback may move into (e.g. the lane the AV is leaving: when nothing is
  /// feasible it brakes in the lane, current, target or one of these, whose braking candidate keeps the most
  /// room). Centres equal to the current or a target lane's are ignored.
  std::vector<double> escape_lane_centres_d_m;
  double speed_limit_mps = 30.0;     ///< upper bound of the target-speed grid
  double desired_speed_mps = 30.0;   ///< speed O_eff measures against
  double origin_arc_length_m = 0.0;  ///< reference-line arc length of the predictor frame's origin
  std::vector<HdvInput> hdvs;
  /// Other vehicles left out as beyond the perception range (counted, not planned against).
  int hdvs_beyond_perception = 0;
  /// The road's lanes (null: no drivable-area check). With it, a candidate whose centre comes closer than half
  /// the AV's width to the road's edge at any sample (a lane that ends, the road's side), or whose front passes
  /// a lane's end, is rejected.
  const RoadGeometry* road = nullptr;
  /// A lateral manoeuvre in progress (replanning must not restart it): candidates that end at
  /// `manoeuvre_target_d_m` take `manoeuvre_time_s` for their lateral motion instead of the config's grid.
  /// manoeuvre_time_s ≤ 0: none in progress.
  double manoeuvre_target_d_m = 0.0;
  double manoeuvre_time_s = 0.0;
};

enum class CandidateKind { kLaneKeep, kLaneChange, kBraking };

/// Why a candidate was rejected; the first violated check in this order.
enum class RejectionReason {
  kNone,
  kSideSlip,        ///< |β_m| > |atan(c μ g)| at some sample
  kOffRoad,         ///< the AV's box leaves the road at some sample (a lane that ends, the road's edge)
  kSafetyDistance,  ///< S < L_ell + S_saf against some HDV at some sample
  kNoPrediction,    ///< the predictor failed, so safety could not be checked
};
inline constexpr int kRejectionReasonCount = 5;
const char* to_string(RejectionReason reason);
const char* to_string(CandidateKind kind);

/// The three TOPSIS criteria of Section IV-B, all costs (lower is better). O_saf sums over the 5 s prediction
/// horizon; O_sta, O_com and O_eff over the horizon or to the end of the candidate's lateral manoeuvre,
/// whichever is later (so that a delayed manoeuvre does not look cheaper for leaving part of itself beyond the
/// horizon).
struct Indicators {
  double safety = 0.0;      ///< O_saf = Σ_m Σ_HDV exp(−(ζ1 Δs² + ζ2 Δd²)) to the nearest ellipse point
  double stability = 0.0;   ///< O_sta = Σ_m β_m² [rad²]
  double comfort = 0.0;     ///< O_com = Σ_m Δθ_m² [rad²], Δθ_m heading change between 5 Hz samples
  double efficiency = 0.0;  ///< O_eff = Σ_m (v_m − v_desired)² [m²/s²] (ours; weight 0 by default)
};

struct Candidate {
  CandidateKind kind = CandidateKind::kLaneKeep;
  double target_d_m = 0.0;
  double target_speed_mps = 0.0;
  double start_delay_s = 0.0;
  double lateral_time_s = 0.0;
  SpeedProfile longitudinal{0.0, 0.0, 0.0, 1.0, 1.0};
  QuinticLateral lateral{0.0, 0.0, 0.0, 0.0, 1.0};
  PlanPath path{};  ///< positions at t = 0.2 … 5.0 s, sent to the predictor
  /// The direction of travel relative to the road at the same instants, atan2(vd, vs) [rad]: the AV's box is
  /// turned by it in the distance constraint.
  std::array<double, kHorizonPoints> path_yaw_rad{};
  Indicators indicators;
  double max_abs_side_slip_rad = 0.0;
  double min_distance_margin_m = 0.0;  ///< min over samples and HDVs of S − (L_ell + S_saf); < 0 violates
  RejectionReason rejection = RejectionReason::kNone;
  bool leaves_road = false;  ///< the AV's box leaves the road at some sample (whatever `rejection` names first)
  double closeness = 0.0;    ///< TOPSIS closeness among the feasible candidates (0 if not ranked)
  bool feasible() const { return rejection == RejectionReason::kNone; }
};

/// One MPC reference sample in the world frame.
struct ReferencePoint {
  double t_s = 0.0;
  double x_m = 0.0;
  double y_m = 0.0;
  double heading_rad = 0.0;  ///< direction of travel (CCW from +x)
  double speed_mps = 0.0;
  double curvature_1pm = 0.0;
  double s_m = 0.0;  ///< predictor frame
  double d_m = 0.0;
};

enum class PlannerStatus {
  kOk,  ///< a feasible candidate was chosen by TOPSIS
  /// As kOk, but the interactive prediction failed for some HDV and the fallback (constant velocity) answered
  /// for it (PlannerResult::prediction_fallbacks, the reasons in `message`).
  kPredictionFallback,
  kFallbackBraking,   ///< no regular candidate was feasible: the braking candidate with the most room
  kPredictionFailed,  ///< a prediction failed or was malformed: braking, unchecked
  kInvalidInput,      ///< non-finite or inconsistent input: braking from the given state, unchecked
};
const char* to_string(PlannerStatus status);
/// Whether the status means the reference is a braking fallback (no TOPSIS choice).
inline bool is_braking(PlannerStatus status) {
  return status != PlannerStatus::kOk && status != PlannerStatus::kPredictionFallback;
}

struct PlannerResult {
  PlannerStatus status = PlannerStatus::kOk;
  std::string message;
  std::vector<Candidate> candidates;  ///< in generation order; the braking fallbacks last (current lane first,
                                      ///< then one per target and escape lane)
  int chosen = -1;
  int feasible_count = 0;                                     ///< feasible regular (non-braking) candidates
  std::array<int, kRejectionReasonCount> rejection_counts{};  ///< indexed by RejectionReason
  std::vector<PredictionResult> predictions;                  ///< one per HDV (after any fallback)
  /// HDVs whose interactive prediction failed and were predicted by the fallback instead (each counted
  /// once per cycle; the reasons are in `message`).
  int prediction_fallbacks = 0;
  std::vector<std::string> prediction_source;  ///< per HDV: the name of the predictor whose answer was used
  std::vector<ReferencePoint> reference;       ///< chosen candidate, t = 0 … 5 s at reference_step_s
};

/// One planning cycle (see the file comment). Deterministic in its inputs; never throws for run-time
/// failures: an interactive prediction that fails falls back to the fallback predictor for that HDV; a
/// fallback prediction that fails, a missing error region with use_uncertainty, or invalid input gives the
/// braking candidate with the matching status. Preconditions: `config` valid (as after load()); the
/// ReferenceLine covers the origin.
PlannerResult plan_cycle(const PlannerInput& input, const PlannerPredictors& predictors,
                         const ReferenceLine& reference_line, const PlannerConfig& config,
                         const vehicle::VehicleParams& vehicle);
/// The same with one predictor for every HDV (also as its own fallback).
PlannerResult plan_cycle(const PlannerInput& input, const HdvPredictor& predictor, const ReferenceLine& reference_line,
                         const PlannerConfig& config, const vehicle::VehicleParams& vehicle);

/// Samples a candidate at time t [s] in the predictor frame (used for the reference and by tests).
struct CandidateState {
  double s_m = 0.0;
  double d_m = 0.0;
  double vs_mps = 0.0;
  double vd_mps = 0.0;
  double as_mps2 = 0.0;
  double ad_mps2 = 0.0;
};
CandidateState sample(const Candidate& candidate, double t_s);

}  // namespace iaplan::plan
