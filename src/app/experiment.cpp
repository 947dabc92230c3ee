#include "app/experiment.hpp"

#include "app/experiment_tables.hpp"

#include "app/batch.hpp"
#include "app/resume.hpp"
#include "app/worker_pool.hpp"
#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/config/reader.hpp"
#include "iaplan/data/run_output.hpp"
#include "iaplan/sim/episode.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <iterator>
#include <memory>
#include <set>

namespace iaplan::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kLowSpeedLimit_mps = 80.0 / 3.6;  // --scenario roads at most this fast are "low"

std::string speed_class_of(const AppConfig& config) {
  const RoadGeometry road = sim::load_road(config.sim);
  double limit = 0.0;
  for (const LaneInfo& lane : road.lanes) {
    limit = std::max(limit, lane.speed_limit_mps);
  }
  return limit <= kLowSpeedLimit_mps + 1e-6 ? "low" : "high";
}

// A variant's configuration: the base config with the variant's difference applied.
AppConfig variant_config(const AppConfig& base, const std::string& name, const VariantSpec& spec) {
  AppConfig c = base;
  const std::string what = "variant '" + name + "'";
  if (spec.policy == "pipeline") {
    c.pipeline.predictor = spec.predictor.empty() ? base.pipeline.predictor : spec.predictor;
    if (c.predictors.count(c.pipeline.predictor) == 0) {
      throw InputError(what + " uses predictor '" + c.pipeline.predictor + "', which " + base.source +
                       " does not define under predictors:");
    }
    c.planner.use_uncertainty = spec.use_uncertainty;
  }
  set_policy(c, spec.policy, what);
  return c;
}

// The keys a resumed experiment must share with the one that wrote the directory.
json experiment_identity(const ExperimentInfo& info) {
  json sc = json::array();
  for (const auto& s : info.scenarios) {
    sc.push_back(s.speed_class + ":" + s.sumocfg);
  }
  return {{"command", "experiment"},
          {"config_hash", info.config_hash},
          {"seed", info.seed},
          {"episodes_requested", info.episodes_requested},
          {"shard", info.shard_count > 0 ? std::to_string(info.shard_index) + "/" + std::to_string(info.shard_count)
                                         : std::string("none")},
          {"variants", info.variants},
          {"scenarios", sc},
          {"sumo_version", info.sumo_version}};
}

// Readies the experiment directory (app/resume.hpp): refuses an existing experiment unless --overwrite or
// --resume, and with --resume a different experiment, naming the differences.
void prepare_experiment_dir(const fs::path& out, const ExperimentInfo& info, bool resume, bool overwrite) {
  const json identity = experiment_identity(info);
  const bool finished = fs::exists(out / "manifest.json");
  if (resume && has_progress(out)) {
    check_same_run(identity, read_progress(out), out / "progress.json", "--resume");
  } else if (resume && finished) {
    check_same_run(identity, experiment_identity(read_experiment_info(out)), out / "manifest.json", "--resume");
  } else if (!resume && !overwrite && (finished || has_progress(out))) {
    throw InputError("output directory '" + out.string() + "' already holds " +
                     (finished ? "an experiment (manifest.json)" : "an interrupted experiment (progress.json)") +
                     ": pass --resume to continue it" + (finished ? " (redoes its failed runs)" : "") +
                     ", --overwrite to replace it, or choose another --out");
  }
  write_progress(out, identity);
}

}  // namespace

bool is_experiment_dir(const fs::path& dir) {
  const fs::path m = dir / "manifest.json";
  if (!fs::exists(m)) {
    return false;
  }
  const json j = json::parse(read_file(m), nullptr, false);
  return j.is_object() && j.value("format", "") == "iaplan-experiment";
}

ExperimentSummary run_experiment(const AppConfig& config, const ExperimentOptions& options) {
  const fs::path out(options.out_dir);
  const std::vector<std::string> variants = options.variants.empty() ? config.experiment.variants : options.variants;
  if (variants.empty()) {
    throw InputError("experiment: no variants (experiment.variants or --variants)");
  }
  std::set<std::string> seen;
  for (const auto& v : variants) {
    if (config.experiment.definitions.count(v) == 0) {
      std::string known;
      for (const auto& [name, spec] : config.experiment.definitions) {
        known += (known.empty() ? "" : ", ") + name;
      }
      throw InputError("experiment: unknown variant '" + v + "' (known: " + known + ")");
    }
    if (!seen.insert(v).second) {
      throw InputError("experiment: variant '" + v + "' given twice");
    }
  }
  // Scenarios: the config's list, or one (--scenario or scenario.sumocfg) with its speed class.
  std::vector<ScenarioSpec> scenarios = config.experiment.scenarios;
  if (!options.scenario.empty() || scenarios.empty()) {
    AppConfig one = config;
    if (!options.scenario.empty()) {
      one.sim.scenario.sumocfg = options.scenario;
    }
    scenarios = {{speed_class_of(one), one.sim.scenario.sumocfg}};
  }
  // Every variant's policy and every (variant, scenario) config, built here before the workers fork (models
  // loaded once, bad input reported once).
  std::vector<std::unique_ptr<sim::AvPolicy>> policies;
  std::vector<std::vector<AppConfig>> configs(variants.size());
  for (std::size_t v = 0; v < variants.size(); ++v) {
    const AppConfig vc = variant_config(config, variants[v], config.experiment.definitions.at(variants[v]));
    policies.push_back(make_policy(vc));
    for (const ScenarioSpec& s : scenarios) {
      AppConfig sc = vc;
      sc.sim.scenario.sumocfg = s.sumocfg;
      sim::load_road(sc.sim);  // validates the scenario (InputError naming it)
      configs[v].push_back(sc);
    }
  }
  const std::vector<int> episodes = shard_indices(options.episodes, options.shard_index, options.shard_count);
  ExperimentInfo info;
  info.config_hash = config.config_hash;
  info.seed = config.sim.seed;
  info.episodes_requested = options.episodes;
  info.shard_index = options.shard_index;
  info.shard_count = options.shard_count;
  info.variants = variants;
  info.reference_variant = config.experiment.reference_variant;
  for (const auto& sc : scenarios) {
    info.scenarios.push_back({sc.speed_class, fs::path(sc.sumocfg).filename().string()});
  }
  info.bootstrap_resamples = config.experiment.bootstrap_resamples;
  info.bootstrap_seed = config.experiment.bootstrap_seed;
  info.sumo_version = sim::sumo_version();
  prepare_experiment_dir(out, info, options.resume, options.overwrite);

  // Every (speed class, variant) run directory, with the episodes a resumed run finds complete.
  const int v_count = static_cast<int>(variants.size());
  const int n_scen = static_cast<int>(scenarios.size());
  const auto run_info_of = [&](int s, int v) {
    data::RunInfo ri;
    ri.command = "experiment";
    ri.config_hash = config.config_hash;
    ri.scenario = fs::path(scenarios[s].sumocfg).filename().string();
    ri.mode = "av_hdv";
    ri.policy = configs[v][s].policy;
    ri.sumo_version = info.sumo_version;
    ri.seed = config.sim.seed;
    ri.episodes_requested = options.episodes;
    ri.shard_index = options.shard_index;
    ri.shard_count = options.shard_count;
    return ri;
  };
  const auto episodes_of = [&](int s) {
    std::vector<int> indices;
    std::copy_if(episodes.begin(), episodes.end(), std::back_inserter(indices), [&](int e) { return e % n_scen == s; });
    return indices;
  };
  std::vector<std::vector<std::set<int>>> done(scenarios.size(), std::vector<std::set<int>>(variants.size()));
  int kept = 0;
  for (int s = 0; s < n_scen; ++s) {
    for (int v = 0; v < v_count; ++v) {
      const fs::path dir = experiment_run_dir(out, scenarios[s].speed_class, variants[v]);
      done[s][v] = prepare_run_dir(dir, run_identity(run_info_of(s, v)), episodes_of(s), options.resume, true);
      kept += static_cast<int>(done[s][v].size());
      fs::create_directories(dir / "episodes");
      write_file_atomic(dir / "road.json", sim::load_road(configs[v][s].sim).to_json());
    }
  }
  // Tasks in episode-major order: every (episode, variant) not yet complete.
  std::vector<std::pair<int, int>> todo;
  for (const int e : episodes) {
    for (int v = 0; v < v_count; ++v) {
      if (done[e % n_scen][v].count(e) == 0) {
        todo.emplace_back(e, v);
      }
    }
  }
  const int total = static_cast<int>(episodes.size()) * v_count;
  if (kept > 0) {
    std::fprintf(stderr, "[iaplan] resuming: %d of %d runs complete and kept, %zu to run\n", kept, total, todo.size());
  }
  Progress progress(static_cast<int>(todo.size()), options.progress, "runs");
  PoolOptions pool;
  pool.jobs = options.jobs;
  pool.progress = &progress;
  pool.stop_on_signal = true;
  const auto run = [&](int t) {
    const auto [episode, v] = todo[static_cast<std::size_t>(t)];
    const int s = episode % n_scen;
    const fs::path dir = experiment_run_dir(out, scenarios[static_cast<std::size_t>(s)].speed_class, variants[v]);
    return run_and_write(configs[v][s], policies[v].get(), episode, dir).status == sim::EpisodeStatus::kOk;
  };
  const PoolResult result = run_in_workers(static_cast<int>(todo.size()), run, pool);
  throw_on_task_error(result.task_errors, options.out_dir);
  ExperimentSummary summary;
  summary.wall_s = progress.elapsed_s();
  summary.total = total;
  if (result.stop_signal != 0 && (!result.not_started.empty() || !result.lost.empty())) {
    summary.stop_signal = result.stop_signal;
    summary.finished = kept + progress.ok() + progress.failed() - static_cast<int>(result.lost.size());
    return summary;
  }
  std::map<std::pair<int, int>, std::string> lost;  // (episode, variant) → why
  for (const auto& [t, why] : result.lost) {
    lost[todo[static_cast<std::size_t>(t)]] = why;
  }

  // One run manifest per (speed class, variant), then the experiment's tables.
  for (int s = 0; s < n_scen; ++s) {
    for (int v = 0; v < v_count; ++v) {
      const std::vector<int> indices = episodes_of(s);
      std::map<int, std::string> lost_here;
      for (std::size_t k = 0; k < indices.size(); ++k) {
        const auto it = lost.find({indices[k], v});
        if (it != lost.end()) {
          lost_here[static_cast<int>(k)] = it->second;
        }
      }
      BatchSummary counts;
      const fs::path dir = experiment_run_dir(out, scenarios[s].speed_class, variants[v]);
      write_file_atomic(dir / "manifest.json",
                        assemble_manifest(run_info_of(s, v), indices, dir, lost_here, counts).to_json());
      finish_run_dir(dir);
      summary.ok += counts.ok;
      summary.failed += counts.failed;
    }
  }
  summary.summary_markdown = write_experiment_tables(out, info);
  finish_run_dir(out);
  summary.wall_s = progress.elapsed_s();
  return summary;
}

void merge_experiments(const std::vector<fs::path>& inputs, const fs::path& out) {
  if (inputs.empty()) {
    throw InputError("merge: no input directories given");
  }
  std::vector<ExperimentInfo> infos;
  for (const auto& dir : inputs) {
    infos.push_back(read_experiment_info(dir));
  }
  const ExperimentInfo& first = infos.front();
  for (std::size_t i = 1; i < infos.size(); ++i) {
    const ExperimentInfo& info = infos[i];
    auto mismatch = [&](const std::string& what) {
      throw InputError("merge: '" + inputs[i].string() + "' and '" + inputs.front().string() + "' differ in " + what +
                       ": shards must come from the same experiment");
    };
    if (info.config_hash != first.config_hash) mismatch("config hash");
    if (info.seed != first.seed) mismatch("seed");
    if (info.episodes_requested != first.episodes_requested) mismatch("episode count");
    if (info.variants != first.variants) mismatch("variants");
    if (info.shard_count != first.shard_count) mismatch("shard count");
    if (info.scenarios.size() != first.scenarios.size()) mismatch("scenarios");
  }
  // Each (speed class, variant) run merges like any sharded run (disjoint, complete, same provenance).
  for (const ScenarioSpec& s : first.scenarios) {
    for (const std::string& v : first.variants) {
      std::vector<fs::path> parts;
      for (const auto& dir : inputs) {
        parts.push_back(experiment_run_dir(dir, s.speed_class, v));
      }
      data::merge_runs(parts, experiment_run_dir(out, s.speed_class, v));
    }
  }
  ExperimentInfo merged = first;
  merged.shard_index = 0;
  merged.shard_count = 0;
  write_experiment_tables(out, merged);
}

}  // namespace iaplan::app
