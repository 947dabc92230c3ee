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
  // Every HDV's state now and lane: the neighbour candidates of each scene.
  std::vector<const OtherVehicle*> hdvs;
  std::vector<NeighbourCandidate> candidates;
  for (const auto& [id, o] : snap.vehicles) {
    if (id == kEgoId) continue;
    const auto& history = world.vehicle(id).history;
    hdvs.push_back(&o);
    candidates.push_back({history.empty() ? RoadState{o.frenet.s_m, o.frenet.d_m, 0.0, 0.0} : history.back(),
                          road.lane_at(o.frenet.s_m, o.frenet.d_m)});
  }
  // The scene of one AV–HDV pair: both histories, the road along the HDV's lane, and the HDV's neighbours
  // (the other HDVs, chosen by select_neighbours as the data sets choose them).
  auto scene_with = [&](const OtherVehicle& other) {
    PredictionScene scene = av_only;
    fill_history(world.vehicle(other.id).history, origin, scene.hdv_history, scene.hdv_history_valid);
    const int lane = road.lane_at(other.frenet.s_m, other.frenet.d_m);
    scene.road = road.samples(std::min(ego.frenet.s_m, other.frenet.s_m) - kRoadBehind_m, origin, lane);
    std::vector<NeighbourCandidate> others;
    std::vector<const OtherVehicle*> ids;
    for (std::size_t i = 0; i < hdvs.size(); ++i) {
      if (hdvs[i]->id == other.id) continue;
      others.push_back(candidates[i]);
      ids.push_back(hdvs[i]);
    }
    const auto& history = world.vehicle(other.id).history;
    const RoadState now = history.empty() ? RoadState{other.frenet.s_m, other.frenet.d_m, 0.0, 0.0} : history.back();
    const std::vector<int> chosen = select_neighbours(now, lane, others);
    for (std::size_t n = 0; n < chosen.size(); ++n) {
      NeighbourHistory& out = scene.neighbours[n];
      fill_history(world.vehicle(ids[static_cast<std::size_t>(chosen[n])]->id).history, origin, out.history, out.valid);
    }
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
