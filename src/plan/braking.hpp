#pragma once
// The planner's braking fallback (docs/planning_control.md, "Candidate set" and "TOPSIS"): the braking
// candidates of a planning cycle and the choice among them when no regular candidate is feasible. Internal to
// src/plan (planner.cpp is the only user).

#include "iaplan/plan/planner.hpp"

#include <functional>
#include <vector>

namespace iaplan::plan::detail {

/// One braking candidate per lane, in order: the current lane, then each target and escape lane (duplicates
/// dropped). Each brakes at braking_decel with braking_jerk to a stop; its lateral motion takes the lane's
/// manoeuvre time (`lateral_time_s(target_d)`: the grid's, or what remains of the manoeuvre in progress), at
/// most braking_lateral_share of the time to the standstill and at least braking_min_lateral_s. With
/// braking_quick_lateral_share > 0 they are followed, in the same lane order, by the quick returns: the same
/// braking with the lateral motion in that share of the time (at least braking_quick_min_lateral_s), for each lane
/// where that is shorter and the AV is not already at rest on the lane's centre.
std::vector<Candidate> braking_candidates(const PlannerInput& in, const PlannerConfig& cfg,
                                          const std::function<double(double)>& lateral_time_s);

/// The braking candidate (indices `first` … end) to follow when nothing regular is feasible: the one that
/// continues the manoeuvre in progress (else the current lane's, at `first`), unless another within the
/// side-slip limit and braking_max_escape_heading_rad has braking_switch_margin_m more clearance margin. A
/// quick return into the incumbent's lane needs no such extra margin: only more than the incumbent's. Braking
/// into another lane than the AV's that would cut in front of an HDV behind there closer than its stopping
/// distance (cuts_in_front_of_a_follower) counts as a swerve.
int choose_braking(const std::vector<Candidate>& candidates, int first, const PlannerInput& in,
                   const PlannerConfig& cfg, double av_length_m);

/// Whether braking candidate `c` goes into another lane than the AV's and leaves some HDV behind in that lane
/// less than RSS's safe distance to stop behind the braking AV (PlannerConfig::braking_escape_follower_decel_mps2).
bool cuts_in_front_of_a_follower(const Candidate& c, const PlannerInput& in, const PlannerConfig& cfg,
                                 double av_length_m);

}  // namespace iaplan::plan::detail
