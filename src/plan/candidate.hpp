#pragma once
// Building one planner candidate from the AV's state (internal to src/plan): the speed profile and the
// quintic lateral motion of paper Section IV-A. Used by the regular candidate set (planner.cpp) and the
// braking fallback (braking.cpp).

#include "iaplan/plan/planner.hpp"

namespace iaplan::plan::detail {

/// A candidate from the AV's state in `in`: speed profile from the AV's along-road speed and acceleration to
/// target_speed (a_max `accel`, jerk `jerk`), lateral quintic from its offset, lateral speed and acceleration
/// to target_d over lateral_time seconds after `delay`.
Candidate make_candidate(CandidateKind kind, const PlannerInput& in, double target_d, double target_speed, double delay,
                         double lateral_time, double accel, double jerk);

}  // namespace iaplan::plan::detail
