#pragma once
// Building one planner candidate from the AV's state (internal to src/plan): the speed profile and the
// quintic lateral motion of paper Section IV-A. Used by the regular candidate set (planner.cpp) and the
// braking fallback (braking.cpp).

#include "iaplan/plan/planner.hpp"

#include <cmath>
#include <vector>

namespace iaplan::plan::detail {

/// A candidate from the AV's state in `in`: speed profile from the AV's along-road speed and acceleration to
/// target_speed (a_max `accel`, jerk `jerk`), lateral quintic from its offset, lateral speed and acceleration
/// to target_d over lateral_time seconds after `delay`.
/// A car cannot move sideways without moving along: from below `lateral_start_speed` [m/s] (e.g. a standstill
/// at a lane's end) the lateral motion starts only once the speed profile reaches it, and a lane-keeping
/// candidate whose target speed stays below it holds its lateral offset (0: no such rule).
Candidate make_candidate(CandidateKind kind, const PlannerInput& in, double target_d, double target_speed, double delay,
                         double lateral_time, double accel, double jerk, double lateral_start_speed = 0.0);

/// |ḋ| [m/s] and |d̈| [m/s²] (and, for braking's quick return, |d − centre| [m]) below which the AV is at rest
/// laterally: a lane change may then start later, and a quick return would be the regular braking's path.
constexpr double kAtRestLateral = 0.05;
inline bool at_rest_laterally(const PlannerInput& in) {
  return std::abs(in.av.vd_mps) < kAtRestLateral && std::abs(in.av_accel_d_mps2) < kAtRestLateral;
}

/// Step 1: the candidate set, in a fixed order (lane keeping per speed, then lane changes per target lane,
/// speed, lateral time and delay; the braking fallbacks last; speeds by increasing |offset|).
std::vector<Candidate> generate_candidate_set(const PlannerInput& in, const PlannerConfig& cfg);

}  // namespace iaplan::plan::detail
