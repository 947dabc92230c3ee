#include "app/batch.hpp"

#include "app/metric_fields.hpp"

#include "iaplan/runs/resume.hpp"
#include "iaplan/runs/worker_pool.hpp"
#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/data/episode_csv.hpp"
#include "iaplan/data/prediction_log.hpp"
#include "iaplan/data/run_output.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdio>
#include <filesystem>
#include <regex>

namespace iaplan::app {
namespace {

namespace fs = std::filesystem;

fs::path part_path(const fs::path& out, const std::string& name) { return out / ".parts" / (name + ".json"); }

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
  const nlohmann::json part = {{"index", entry.index},   {"name", entry.name},         {"status", entry.status},
                               {"reason", entry.reason}, {"checksum", entry.checksum}, {"summary", entry.summary}};
  write_file_atomic(part_path(out, name), part.dump());
  return r;
}

void parse_shard(const std::string& text, int& index, int& count) {
  static const std::regex pattern(R"(^([0-9]{1,6})/([0-9]{1,6})$)");
  std::smatch m;
  if (!std::regex_match(text, m, pattern)) {
    throw InputError("--shard '" + text + "': expected i/N with 1 <= i <= N, e.g. --shard 2/8");
  }
  index = std::stoi(m[1]);
  count = std::stoi(m[2]);
  if (count < 1 || index < 1 || index > count) {
    throw InputError("--shard '" + text + "': expected i/N with 1 <= i <= N (shards are numbered from 1)");
  }
}

std::vector<int> shard_indices(int episodes, int shard_index, int shard_count) {
  std::vector<int> indices;
  for (int i = 0; i < episodes; ++i) {
    if (shard_count == 0 || i % shard_count == shard_index - 1) {
      indices.push_back(i);
    }
  }
  return indices;
}

data::RunInfo run_info(const AppConfig& config, const BatchOptions& options) {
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

std::vector<int> remaining(const std::vector<int>& indices, const std::set<int>& done) {
  std::vector<int> todo;
  for (const int i : indices) {
    if (done.count(i) == 0) {
      todo.push_back(i);
    }
  }
  return todo;
}

void throw_on_task_error(const std::vector<int>& task_errors, const std::string& out) {
  if (!task_errors.empty()) {
    throw std::runtime_error(
        "a worker process could not finish its episode (its message is above); the run "
        "stopped. The finished episodes are kept in '" +
        out + "'. " + resume_hint());
  }
}

namespace {
std::vector<std::string>& command_words() {
  static std::vector<std::string> words;
  return words;
}
}  // namespace

void set_command_line(int argc, char** argv) { command_words().assign(argv + 1, argv + argc); }

std::string resume_hint() {
  std::string line = "iaplan";
  bool has_resume = false;
  for (const std::string& w : command_words()) {
    if (w == "--overwrite") {
      continue;
    }
    has_resume = has_resume || w == "--resume";
    const bool quote = w.empty() || w.find_first_of(" \t'\"\\$;&|<>()*?") != std::string::npos;
    line += " " + (quote ? "'" + w + "'" : w);
  }
  return "Resume with:\n  " + line + (has_resume ? "" : " --resume");
}

BatchSummary run_batch(const AppConfig& config, const BatchOptions& options) {
  const fs::path out(options.out_dir);
  // Validate the scenario and build the policy (loading its models) once, in this process, before any worker
  // starts: a bad input is one clear error (exit 2), and the workers inherit what was loaded.
  const RoadGeometry road = sim::load_road(config.sim);
  const std::unique_ptr<sim::AvPolicy> policy = make_policy(config);

  const std::vector<int> indices = options.only_episode >= 0
                                       ? std::vector<int>{options.only_episode}
                                       : shard_indices(options.episodes, options.shard_index, options.shard_count);
  const data::RunInfo info = run_info(config, options);
  const std::set<int> done =
      runs::prepare_run_dir(out, runs::run_identity(info), indices, options.resume, options.overwrite);
  const std::vector<int> todo = remaining(indices, done);
  fs::create_directories(out / "episodes");
  write_file_atomic(out / "road.json", road.to_json());
  if (!done.empty()) {
    std::fprintf(stderr, "[iaplan] resuming: %zu of %zu episodes complete and kept, %zu to run\n", done.size(),
                 indices.size(), todo.size());
  }

  runs::Progress progress(static_cast<int>(todo.size()), options.progress, "episodes");
  runs::PoolOptions pool;
  pool.jobs = options.jobs;
  pool.progress = &progress;
  pool.stop_on_signal = true;
  const auto run = [&](int k) {
    return run_and_write(config, policy.get(), todo[static_cast<std::size_t>(k)], out).status ==
           sim::EpisodeStatus::kOk;
  };
  const runs::PoolResult result = runs::run_in_workers(static_cast<int>(todo.size()), run, pool);
  throw_on_task_error(result.task_errors, options.out_dir);

  BatchSummary summary;
  summary.kept = static_cast<int>(done.size());
  summary.total = static_cast<int>(indices.size());
  summary.wall_s = progress.elapsed_s();
  if (result.stop_signal != 0 && (!result.not_started.empty() || !result.lost.empty())) {
    summary.stop_signal = result.stop_signal;
    summary.finished =
        static_cast<int>(done.size()) + progress.ok() + progress.failed() - static_cast<int>(result.lost.size());
    return summary;
  }
  std::map<int, std::string> lost;  // keyed by position in `indices`
  for (const auto& [k, why] : result.lost) {
    const int index = todo[static_cast<std::size_t>(k)];
    lost[static_cast<int>(std::lower_bound(indices.begin(), indices.end(), index) - indices.begin())] = why;
  }
  const data::Manifest manifest = assemble_manifest(info, indices, out, lost, summary);
  write_file_atomic(out / "manifest.json", manifest.to_json());
  runs::finish_run_dir(out);
  return summary;
}

data::Manifest assemble_manifest(const data::RunInfo& info, const std::vector<int>& indices, const fs::path& out,
                                 const std::map<int, std::string>& lost, BatchSummary& summary) {
  data::Manifest manifest;
  manifest.info = info;
  for (std::size_t k = 0; k < indices.size(); ++k) {
    data::EpisodeEntry e;
    e.index = indices[k];
    e.name = runs::episode_name(e.index);
    const fs::path part = part_path(out, e.name);
    if (fs::exists(part)) {
      const auto j = nlohmann::json::parse(read_file(part));
      e.status = j.at("status").get<std::string>();
      e.reason = j.at("reason").get<std::string>();
      e.checksum = j.at("checksum").get<std::string>();
      e.summary = j.at("summary");
    } else {
      e.status = "failed";
      const auto it = lost.find(static_cast<int>(k));
      e.reason = it != lost.end() ? it->second : "no result written";
    }
    (e.status == "ok" ? summary.ok : summary.failed)++;
    manifest.episodes.push_back(std::move(e));
  }
  fs::remove_all(out / ".parts");
  return manifest;
}

}  // namespace iaplan::app
