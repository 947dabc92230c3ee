#include "iaplan/experiment/episode_runner.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/data/episode_csv.hpp"
#include "iaplan/data/prediction_log.hpp"
#include "iaplan/experiment/metric_fields.hpp"
#include "iaplan/runs/resume.hpp"

#include <cmath>
#include <memory>

namespace iaplan::experiment {
namespace {

namespace fs = std::filesystem;

}  // namespace

nlohmann::json timing_json(const sim::EpisodeTiming& t) {
  return {{"wall_s", t.wall_s},
          {"policy_s", t.policy_s},
          {"mpc_solves", t.mpc_solves},
          {"mpc_solve_s", t.mpc_solve_s},
          {"mpc_max_solve_s", t.mpc_max_solve_s}};
}

nlohmann::json summarize(const sim::EpisodeResult& r, bool av_metrics) {
  nlohmann::json s;
  s["kind"] = r.spec.kind;
  s["ego_lane"] = r.spec.ego_lane;
  s["ego_target_lane"] = r.spec.ego_target_lane;
  s["target_lane"] = r.spec.target_lane;
  s["target_target_lane"] = r.spec.target_target_lane;
  s["sumo_seed"] = r.spec.sumo_seed;
  s["rows"] = r.rows.size();
  s["simulated_s"] = std::round(r.simulated_s * 100.0) / 100.0;
  s["collisions"] = r.collisions.size();
  nlohmann::json events = nlohmann::json::array();
  for (const auto& c : r.collisions) {
    events.push_back({{"time_s", std::round(c.time_s * 100.0) / 100.0},
                      {"vehicles", {c.first, c.second}},
                      {"seen_by_boxes", c.seen_by_boxes},
                      {"seen_by_sumo", c.seen_by_sumo}});
  }
  s["collision_events"] = events;
  s["min_distance_m"] = std::round(r.min_distance_m * 1000.0) / 1000.0;
  s["ego_lane_change_done"] = r.ego_lane_change_done;
  s["target_lane_change_done"] = r.target_lane_change_done;
  s["target_lane_change_time_s"] = r.target_lane_change_time_s;
  s["max_av_pose_error_m"] = std::round(r.max_av_pose_error_m * 1e6) / 1e6;
  s["fallbacks"] = r.fallbacks;
  if (av_metrics) {
    s["ego_lane_change_time_s"] = r.ego_lane_change_time_s;
    s["metrics"] = metrics_json(r.metrics);
  }
  return s;
}

sim::EpisodeResult run_and_write(const AppConfig& config, sim::AvPolicy* policy, int index, const fs::path& out) {
  const std::string name = runs::episode_name(index);
  std::string fcd;
  if (config.sim.scenario.fcd_output) {
    fs::create_directories(out / "fcd");
    fcd = (out / "fcd" / (name + ".xml.tmp")).string();
  }
  sim::EpisodeResult r;
  try {
    r = sim::run_episode(config.sim, index, policy, fcd);
  } catch (const std::exception& e) {
    r.status = sim::EpisodeStatus::kFailed;
    r.reason = e.what();
    r.spec.name = name;
  }
  data::EpisodeEntry entry;
  entry.index = index;
  entry.name = name;
  entry.status = r.status == sim::EpisodeStatus::kOk ? "ok" : "failed";
  entry.reason = r.reason;
  const std::string csv = data::episode_csv(r.rows);
  entry.checksum = fnv1a_hex(csv);
  entry.summary = summarize(r, config.sim.encounter.mode == "av_hdv");
  write_file_atomic(data::episode_csv_path(out, name), csv);
  if (!r.predictions.empty()) {
    write_file_atomic(data::prediction_log_path(out, name), data::prediction_log_csv(r.predictions, r.road));
  }
  // Wall times in their own file: machine-dependent, outside the checksum, the manifest and the tables.
  write_file_atomic(out / "timing" / (name + ".json"), timing_json(r.timing).dump() + "\n");
  if (!fcd.empty() && fs::exists(fcd)) {
    fs::rename(fcd, out / "fcd" / (name + ".xml"));
  }
  runs::write_part(out, entry);
  return r;
}

data::RunInfo run_info(const AppConfig& config, const runs::BatchOptions& options) {
  data::RunInfo info;
  info.command = options.command;
  info.config_hash = config.config_hash;
  info.scenario = fs::path(config.sim.scenario.sumocfg).filename().string();
  info.mode = config.sim.encounter.mode;
  info.policy = config.sim.encounter.mode == "av_hdv" ? config.policy : std::string();
  info.sumo_version = sim::sumo_version();
  info.seed = config.sim.seed;
  info.episodes_requested = options.episodes;
  info.shard_index = options.shard_index;
  info.shard_count = options.shard_count;
  return info;
}

runs::BatchSummary run_episodes(const AppConfig& config, const runs::BatchOptions& options) {
  // Validate the scenario and build the policy (loading its models) once, in this process, before any worker
  // starts: a bad input is one clear error (exit 2), and the workers inherit what was loaded.
  const RoadGeometry road = sim::load_road(config.sim);
  const std::unique_ptr<sim::AvPolicy> policy = make_policy(config);
  runs::BatchWork work;
  work.on_ready = [&](const fs::path& out) {
    fs::create_directories(out / "episodes");
    write_file_atomic(out / "road.json", road.to_json());
  };
  work.run_episode = [&](int index) {
    return run_and_write(config, policy.get(), index, options.out_dir).status == sim::EpisodeStatus::kOk;
  };
  return runs::run_batch(run_info(config, options), options, work);
}

}  // namespace iaplan::experiment
