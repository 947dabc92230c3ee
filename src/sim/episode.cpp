// One episode (DESIGN.md §4): the step loop. Each phase is a call into the part that owns it: the SUMO
// world (sumo_world.cpp), the observers (observers.cpp, metrics.cpp), the scenario's triggers and response
// profile (scenario_control.cpp), the policy's observation (observation.cpp) and the AV plant (vehicle/).
#include "iaplan/sim/episode.hpp"

#include "iaplan/common/error.hpp"
#include "sim/metrics.hpp"
#include "sim/observation.hpp"
#include "sim/observers.hpp"
#include "sim/scenario_control.hpp"
#include "sim/sumo_world.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iterator>
#include <memory>

namespace iaplan::sim {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// Wall times of a policy step, for the timing report (never read back by the simulation).
void record_timing(const AvDiagnostics& d, double policy_s, EpisodeTiming& timing) {
  timing.policy_s += policy_s;
  if (d.mpc_iterations >= 0) {
    ++timing.mpc_solves;
    timing.mpc_solve_s += d.solve_time_s;
    timing.mpc_max_solve_s = std::max(timing.mpc_max_solve_s, d.solve_time_s);
  }
}

// After a step: false (and the departure recorded) when the AV's centre has left the road, or when SUMO lost it
// where its lane ends just ahead (SUMO's lane stops at the junction before our section boundary: the AV ran
// into the end of its lane). Throws when SUMO lost the AV elsewhere on the road (a failure of the simulation,
// not of the driving).
bool av_still_on_road(const SumoWorld& world, const RoadGeometry& road, const vehicle::State& av, double length_m,
                      double time_s, EpisodeResult& result) {
  constexpr double kJunction_m = 10.0;  // longer than SUMO's junctions between a lane's end and the next edge
  const AvRoadCheck where = world.check_av_on_road(av);
  const bool lane_ends_ahead = road.lane_at(where.frenet.s_m + 0.5 * length_m + kJunction_m, where.frenet.d_m) < 0;
  if (!where.on_road || (!where.mapped_by_sumo && lane_ends_ahead)) {
    result.road_departure = {true, time_s, av.x_m, av.y_m, where.frenet};
    return false;
  }
  if (!where.mapped_by_sumo) {
    char msg[200];
    std::snprintf(msg, sizeof msg,
                  "SUMO placed the AV on no lane at t=%.1f s although it is on the road (x=%.2f m, y=%.2f m, "
                  "d=%.2f m)",
                  time_s, av.x_m, av.y_m, where.frenet.d_m);
    throw std::runtime_error(msg);
  }
  result.max_av_pose_error_m = std::max(result.max_av_pose_error_m, where.pose_error_m);
  return true;
}

}  // namespace

EpisodeResult run_episode(const SimConfig& config, int index, AvPolicy* policy, const std::string& fcd_path) {
  const auto episode_start = Clock::now();  // timing report only
  const RoadGeometry road = load_road(config);
  EpisodeResult result;
  result.road = road;
  result.spec = sample_episode(config, road, index);
  const EpisodeSpec& spec = result.spec;
  const EgoDriver ego = ego_driver(config);
  const bool av_mode = ego != EgoDriver::kSumoHdv;
  const bool plant_av = ego == EgoDriver::kPlantAv;
  const double dt = config.scenario.step_length_s;

  std::unique_ptr<AvPolicy> scripted;
  if (plant_av && policy == nullptr) {
    scripted = std::make_unique<ScriptedLaneChangePolicy>(config.scripted_policy, config.vehicle);
    policy = scripted.get();
  }
  if (plant_av) {
    policy->reset();
  }

  try {
    SumoWorld world(config, spec, road, ego, fcd_path);
    EpisodeLog log(dt, plant_av);
    CollisionMonitor collisions;
    MetricsObserver metrics(config.metrics, road, spec, dt);
    EncounterTriggers triggers(config.encounter, spec, !plant_av);
    EgoDecisions decisions(config.encounter, spec, road, !plant_av);
    SpeedChanges speed_changes(spec);
    const TargetResponseConfig& response =
        av_mode ? config.av_response.target_response : config.encounter.target_response;
    std::vector<TargetResponder> responders{TargetResponder(response, spec.target_response, kTargetId)};
    for (const auto& b : spec.background) {
      if (b.response.kind != EpisodeSpec::TargetResponse::Kind::kNone) {
        responders.emplace_back(response, b.response, b.id);
      }
    }
    vehicle::State av = plant_av ? world.inserted_av_state() : vehicle::State{};
    double av_accel_mps2 = 0.0;
    AvDiagnostics diagnostics;
    if (ego == EgoDriver::kSumoAv) {
      diagnostics.mpc_status = "sumo_driver";
    }

    while (world.encounter_present()) {
      const Snapshot snap = world.observe(av, av_accel_mps2);            // 1. observe
      log.record(snap, world.vehicles(), av, diagnostics, result.rows);  // 2. log
      collisions.check(snap, world.sumo_collisions(), result);           // 3. collisions and proximity
      update_lane_change_progress(snap, spec, road, result);
      if (av_mode) {  // the AV's row of this step (rows are in id order)
        const auto av_row = std::distance(snap.vehicles.begin(), snap.vehicles.find(kEgoId));
        metrics.observe(snap, result.rows[result.rows.size() - snap.vehicles.size() + av_row], diagnostics);
      }
      result.simulated_s = snap.time_s;
      if (snap.time_s >= config.scenario.duration_s - 1e-9) {
        break;
      }
      triggers.fire(snap, result, world);  // 4. triggers, decisions and responses
      decisions.fire(snap, world);
      speed_changes.fire(snap, world);
      for (TargetResponder& r : responders) {
        r.update(snap, world);
      }
      if (av_mode) {
        const bool target_wants_lane = triggers.target_requested() && !result.target_lane_change_done;
        apply_response_profile(config.av_response, snap, spec, target_wants_lane, world);
      }
      if (plant_av) {
        const auto policy_start = Clock::now();                                                // timing report only
        AvCommand cmd = policy->step(make_observation(snap, world, road, decisions, av, dt));  // 5. policy
        record_timing(cmd.diagnostics, seconds_since(policy_start), result.timing);
        for (PredictionRecord& p : cmd.diagnostics.predictions) {
          result.predictions.emplace_back(snap.time_s, std::move(p));
        }
        cmd.diagnostics.predictions.clear();
        diagnostics = std::move(cmd.diagnostics);
        result.fallbacks += diagnostics.fallback ? 1 : 0;
        const double vx_before = av.vx_mps;
        av = vehicle::step_plant(av, cmd.input, dt, config.vehicle);  // 6. plant
        av_accel_mps2 = (av.vx_mps - vx_before) / dt;
        world.push_av(av);  // 7. push the pose for t + dt
      }
      world.step();  // 8. step
      if (plant_av && world.present(kEgoId) &&
          !av_still_on_road(world, road, av, config.vehicle.length_m, snap.time_s + dt, result)) {
        break;  // 9. a road departure ends the episode (an outcome, counted in the metrics)
      }
    }
    if (av_mode) {
      metrics.finish(spec, result);
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    result.status = EpisodeStatus::kFailed;
    result.reason = e.what();
  }
  result.timing.wall_s = seconds_since(episode_start);
  return result;
}

int run_bare_episode(const SimConfig& config, int index) {
  const RoadGeometry road = load_road(config);
  const EpisodeSpec spec = sample_episode(config, road, index);
  SumoWorld world(config, spec, road, EgoDriver::kSumoHdv, "");
  int steps = 1;
  bool requested = false;
  while (world.time_s() < config.scenario.duration_s - 1e-9) {
    if (!requested && world.time_s() >= std::min(spec.ego_trigger_s, spec.target_trigger_s)) {
      world.request_lane_change(kTargetId, spec.target_target_lane, config.encounter.lane_change_request_s);
      world.request_lane_change(kEgoId, spec.ego_target_lane, config.encounter.lane_change_request_s);
      requested = true;
    }
    world.step();
    ++steps;
  }
  return steps;
}

}  // namespace iaplan::sim
