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

#include <iterator>
#include <memory>

namespace iaplan::sim {

EpisodeResult run_episode(const SimConfig& config, int index, AvPolicy* policy, const std::string& fcd_path) {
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
    MetricsObserver metrics(config.metrics, road, dt);
    EncounterTriggers triggers(config.encounter, spec, !plant_av);
    EgoDecisions decisions(config.encounter, spec, road, !plant_av);
    TargetResponder responder(av_mode ? config.av_response.target_response : config.encounter.target_response, spec);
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
      responder.update(snap, world);
      if (av_mode) {
        const bool target_wants_lane = triggers.target_requested() && !result.target_lane_change_done;
        apply_response_profile(config.av_response, snap, spec, target_wants_lane, world);
      }
      if (plant_av) {
        AvCommand cmd = policy->step(make_observation(snap, world, road, decisions, av, dt));  // 5. policy
        if (cmd.diagnostics.prediction) {
          result.predictions.emplace_back(snap.time_s, std::move(*cmd.diagnostics.prediction));
          cmd.diagnostics.prediction.reset();
        }
        diagnostics = std::move(cmd.diagnostics);
        result.fallbacks += diagnostics.fallback ? 1 : 0;
        const double vx_before = av.vx_mps;
        av = vehicle::step_plant(av, cmd.input, dt, config.vehicle);  // 6. plant
        av_accel_mps2 = (av.vx_mps - vx_before) / dt;
        world.push_av(av);  // 7. push the pose for t + dt
      }
      world.step();  // 8. step
      if (plant_av && world.present(kEgoId)) {
        result.max_av_pose_error_m = std::max(result.max_av_pose_error_m, world.check_av_on_road(av));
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
