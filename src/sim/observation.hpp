#pragma once
// What the AV policy observes each step (private to sim/): the plant state, every other vehicle, and the
// predictor's scene (histories at 5 Hz and the road ahead) for the target HDV.

#include "iaplan/sim/policy.hpp"
#include "sim/scenario_control.hpp"
#include "sim/sumo_world.hpp"

#include <array>
#include <deque>

namespace iaplan::sim {

/// 16 samples at 0.2 s from a 0.1 s history (newest last), shifted to the origin arc length; samples before
/// the first observation repeat the oldest one and are marked invalid.
void fill_history(const std::deque<RoadState>& history, double origin_s_m, std::array<RoadState, kHistoryPoints>& out,
                  std::array<bool, kHistoryPoints>& valid);

/// The policy's observation at the snapshot's time.
AvObservation make_observation(const Snapshot& snap, const SumoWorld& world, const RoadGeometry& road,
                               const EgoDecisions& decisions, const vehicle::State& av, double step_s);

}  // namespace iaplan::sim
