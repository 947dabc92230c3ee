#include "sim/observation.hpp"

#include <algorithm>

namespace iaplan::sim {

void fill_history(const std::deque<RoadState>& history, double origin_s_m, std::array<RoadState, kHistoryPoints>& out,
                  std::array<bool, kHistoryPoints>& valid) {
  const int n = static_cast<int>(history.size());
  for (int i = 0; i < kHistoryPoints; ++i) {
    const int back = 2 * (kHistoryPoints - 1 - i);  // steps before now
    const int idx = n - 1 - back;
    const bool ok = idx >= 0;
    RoadState st = ok ? history[static_cast<std::size_t>(idx)] : history.front();
    st.s_m -= origin_s_m;
    out[static_cast<std::size_t>(i)] = st;
    valid[static_cast<std::size_t>(i)] = ok;
  }
}

AvObservation make_observation(const Snapshot& snap, const SumoWorld& world, const RoadGeometry& road,
                               const EgoDecisions& decisions, const vehicle::State& av, double step_s) {
  const OtherVehicle& ego = snap.ego();
  const OtherVehicle& target = snap.target();
  AvObservation obs;
  obs.time_s = snap.time_s;
  obs.av = av;
  obs.av_frenet = ego.frenet;
  obs.av_lane = road.lane_at(ego.frenet.s_m, ego.frenet.d_m);
  obs.target_lane = decisions.target_lane_at(ego.frenet.s_m);
  obs.target_lane_centre_d_m = decisions.target_lane_centre_d_m();
  obs.lane_change_requested = decisions.lane_change_requested();
  obs.speed_change_mps = decisions.speed_change_mps();
  obs.road = &road;
  obs.step_s = step_s;
  const double origin = ego.frenet.s_m;
  PredictionScene av_only;
  fill_history(world.vehicle(kEgoId).history, origin, av_only.av_history, av_only.av_history_valid);
  // The scene of one AV–HDV pair: both histories and the road along the HDV's lane (as in the data sets).
  auto scene_with = [&](const OtherVehicle& other) {
    PredictionScene scene = av_only;
    fill_history(world.vehicle(other.id).history, origin, scene.hdv_history, scene.hdv_history_valid);
    scene.road = road.samples(std::min(ego.frenet.s_m, other.frenet.s_m) - kRoadBehind_m, origin,
                              road.lane_at(other.frenet.s_m, other.frenet.d_m));
    return scene;
  };
  for (const auto& [id, o] : snap.vehicles) {
    if (id != kEgoId) {
      obs.others.push_back(o);
      obs.other_scenes.push_back(scene_with(o));
    }
  }
  obs.scene = scene_with(target);
  return obs;
}

}  // namespace iaplan::sim
