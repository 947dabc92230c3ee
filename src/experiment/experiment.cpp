#include "iaplan/experiment/experiment.hpp"

#include "experiment/experiment_tables.hpp"

#include "iaplan/experiment/episode_runner.hpp"
#include "iaplan/runs/resume.hpp"
#include "iaplan/runs/worker_pool.hpp"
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

namespace iaplan::experiment {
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

// Readies the experiment directory (iaplan/runs/resume.hpp): refuses an existing experiment unless --overwrite or
// --resume, and with --resume a different experiment, naming the differences.
void prepare_experiment_dir(const fs::path& out, const ExperimentInfo& info, bool resume, bool overwrite) {
  const json identity = experiment_identity(info);
  const bool finished = fs::exists(out / "manifest.json");
  if (resume && runs::has_progress(out)) {
    runs::check_same_run(identity, runs::read_progress(out), out / "progress.json", "--resume");
  } else if (resume && finished) {
    runs::check_same_run(identity, experiment_identity(read_experiment_info(out)), out / "manifest.json", "--resume");
  } else if (!resume && !overwrite && (finished || runs::has_progress(out))) {
    throw InputError("output directory '" + out.string() + "' already holds " +
                     (finished ? "an experiment (manifest.json)" : "an interrupted experiment (progress.json)") +
                     ": pass --resume to continue it" + (finished ? " (redoes its failed runs)" : "") +
                     ", --overwrite to replace it, or choose another --out");
  }
  runs::write_progress(out, identity);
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

namespace {

/// The variants to run (--variants, else experiment.variants), each known and given once.
std::vector<std::string> checked_variants(const AppConfig& config, const ExperimentOptions& options) {
  std::vector<std::string> variants = options.variants.empty() ? config.experiment.variants : options.variants;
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
  return variants;
}

/// The speed classes: the config's list, or one (--scenario or scenario.sumocfg) with its speed class.
std::vector<ScenarioSpec> experiment_scenarios(const AppConfig& config, const ExperimentOptions& options) {
  std::vector<ScenarioSpec> scenarios = config.experiment.scenarios;
  if (!options.scenario.empty() || scenarios.empty()) {
    AppConfig one = config;
    if (!options.scenario.empty()) {
      one.sim.scenario.sumocfg = options.scenario;
    }
    scenarios = {{speed_class_of(one), one.sim.scenario.sumocfg}};
  }
  return scenarios;
}

/// One experiment run: its variants and speed classes, every variant's policy and every (variant, scenario)
/// config (built before the workers fork: models loaded once, bad input reported once), and the run
/// directories of DIR/runs/<speed class>/<variant>/.
class ExperimentRun {
 public:
  ExperimentRun(const AppConfig& config, const ExperimentOptions& options)
      : config_(config),
        options_(options),
        out_(options.out_dir),
        variants_(checked_variants(config, options)),
        scenarios_(experiment_scenarios(config, options)),
        configs_(variants_.size()),
        episodes_(runs::shard_indices(options.episodes, options.shard_index, options.shard_count)) {
    for (std::size_t v = 0; v < variants_.size(); ++v) {
      const AppConfig vc = variant_config(config, variants_[v], config.experiment.definitions.at(variants_[v]));
      policies_.push_back(make_policy(vc));
      for (const ScenarioSpec& sc : scenarios_) {
        AppConfig c = vc;
        c.sim.scenario.sumocfg = sc.sumocfg;
        sim::load_road(c.sim);  // validates the scenario (InputError naming it)
        configs_[v].push_back(c);
      }
    }
    info_ = make_info();
  }

  /// Prepares DIR and every run directory (keeping what a resumed run finds complete); returns the runs
  /// kept.
  int prepare() {
    prepare_experiment_dir(out_, info_, options_.resume, options_.overwrite);
    done_.assign(scenarios_.size(), std::vector<std::set<int>>(variants_.size()));
    int kept = 0;
    for (int s = 0; s < scenario_count(); ++s) {
      for (int v = 0; v < variant_count(); ++v) {
        const fs::path dir = run_dir(s, v);
        done_[s][v] =
            runs::prepare_run_dir(dir, runs::run_identity(run_info(s, v)), episodes_of(s), options_.resume, true);
        kept += static_cast<int>(done_[s][v].size());
        fs::create_directories(dir / "episodes");
        write_file_atomic(dir / "road.json", sim::load_road(configs_[v][s].sim).to_json());
      }
    }
    return kept;
  }

  /// Every (episode, variant) not yet complete, in episode-major order.
  std::vector<std::pair<int, int>> todo() const {
    std::vector<std::pair<int, int>> out;
    for (const int e : episodes_) {
      for (int v = 0; v < variant_count(); ++v) {
        if (done_[e % scenario_count()][v].count(e) == 0) {
          out.emplace_back(e, v);
        }
      }
    }
    return out;
  }

  /// Runs one encounter under one variant and writes its logs; true if the episode finished ok.
  bool run(int episode, int v) const {
    const int s = episode % scenario_count();
    return run_and_write(configs_[v][s], policies_[v].get(), episode, run_dir(s, v)).status == sim::EpisodeStatus::kOk;
  }

  /// One run manifest per (speed class, variant), with the runs the workers lost ((episode, variant) → why),
  /// counted into `summary`; then the experiment's tables.
  void finish(const std::map<std::pair<int, int>, std::string>& lost, ExperimentSummary& summary) const {
    for (int s = 0; s < scenario_count(); ++s) {
      for (int v = 0; v < variant_count(); ++v) {
        const std::vector<int> indices = episodes_of(s);
        std::map<int, std::string> lost_here;
        for (std::size_t k = 0; k < indices.size(); ++k) {
          const auto it = lost.find({indices[k], v});
          if (it != lost.end()) {
            lost_here[static_cast<int>(k)] = it->second;
          }
        }
        runs::BatchSummary counts;
        const fs::path dir = run_dir(s, v);
        write_file_atomic(dir / "manifest.json",
                          runs::assemble_manifest(run_info(s, v), indices, dir, lost_here, counts).to_json());
        runs::finish_run_dir(dir);
        summary.ok += counts.ok;
        summary.failed += counts.failed;
      }
    }
    summary.summary_markdown = write_experiment_tables(out_, info_);
    runs::finish_run_dir(out_);
  }

  int total_runs() const { return static_cast<int>(episodes_.size()) * variant_count(); }

 private:
  int variant_count() const { return static_cast<int>(variants_.size()); }
  int scenario_count() const { return static_cast<int>(scenarios_.size()); }
  fs::path run_dir(int s, int v) const {
    return experiment_run_dir(out_, scenarios_[static_cast<std::size_t>(s)].speed_class, variants_[v]);
  }

  ExperimentInfo make_info() const {
    ExperimentInfo info;
    info.config_hash = config_.config_hash;
    info.seed = config_.sim.seed;
    info.episodes_requested = options_.episodes;
    info.shard_index = options_.shard_index;
    info.shard_count = options_.shard_count;
    info.variants = variants_;
    info.reference_variant = config_.experiment.reference_variant;
    for (const auto& sc : scenarios_) {
      info.scenarios.push_back({sc.speed_class, fs::path(sc.sumocfg).filename().string()});
    }
    info.bootstrap_resamples = config_.experiment.bootstrap_resamples;
    info.bootstrap_seed = config_.experiment.bootstrap_seed;
    info.sumo_version = sim::sumo_version();
    return info;
  }

  data::RunInfo run_info(int s, int v) const {
    data::RunInfo ri;
    ri.command = "experiment";
    ri.config_hash = config_.config_hash;
    ri.scenario = fs::path(scenarios_[s].sumocfg).filename().string();
    ri.mode = "av_hdv";
    ri.policy = configs_[v][s].policy;
    ri.sumo_version = info_.sumo_version;
    ri.seed = config_.sim.seed;
    ri.episodes_requested = options_.episodes;
    ri.shard_index = options_.shard_index;
    ri.shard_count = options_.shard_count;
    return ri;
  }

  /// The episodes of this shard that run on speed class s (episode i on the (i mod n)-th).
  std::vector<int> episodes_of(int s) const {
    std::vector<int> indices;
    std::copy_if(episodes_.begin(), episodes_.end(), std::back_inserter(indices),
                 [&](int e) { return e % scenario_count() == s; });
    return indices;
  }

  const AppConfig& config_;
  const ExperimentOptions& options_;
  const fs::path out_;
  const std::vector<std::string> variants_;
  const std::vector<ScenarioSpec> scenarios_;
  std::vector<std::unique_ptr<sim::AvPolicy>> policies_;
  std::vector<std::vector<AppConfig>> configs_;
  const std::vector<int> episodes_;
  ExperimentInfo info_;
  std::vector<std::vector<std::set<int>>> done_;
};

}  // namespace

ExperimentSummary run_experiment(const AppConfig& config, const ExperimentOptions& options) {
  ExperimentRun experiment(config, options);
  const int kept = experiment.prepare();
  const std::vector<std::pair<int, int>> todo = experiment.todo();
  const int total = experiment.total_runs();
  if (kept > 0) {
    std::fprintf(stderr, "[iaplan] resuming: %d of %d runs complete and kept, %zu to run\n", kept, total, todo.size());
  }
  runs::Progress progress(static_cast<int>(todo.size()), options.progress, "runs");
  runs::PoolOptions pool;
  pool.jobs = options.jobs;
  pool.progress = &progress;
  pool.stop_on_signal = true;
  const auto run = [&](int t) {
    const auto [episode, v] = todo[static_cast<std::size_t>(t)];
    return experiment.run(episode, v);
  };
  const runs::PoolResult result = runs::run_in_workers(static_cast<int>(todo.size()), run, pool);
  runs::throw_on_task_error(result.task_errors, options.out_dir);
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
  experiment.finish(lost, summary);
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

}  // namespace iaplan::experiment
