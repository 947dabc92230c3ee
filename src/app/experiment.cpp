#include "app/experiment.hpp"

#include "app/batch.hpp"
#include "app/resume.hpp"
#include "app/worker_pool.hpp"
#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/common/statistics.hpp"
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

fs::path run_dir(const fs::path& out, const std::string& speed_class, const std::string& variant) {
  return out / "runs" / speed_class / variant;
}

// ---- the metrics table ----------------------------------------------------------------------------------

struct MetricRow {
  int episode = 0;
  std::string variant;
  std::string speed_class;
  std::string status;
  sim::EpisodeMetrics m;
};

struct MetricColumn {
  const char* name;
  bool rate;  // a 0/1 outcome (Wilson interval) rather than a quantity (bootstrap interval)
  std::function<double(const sim::EpisodeMetrics&)> get;
};

const std::vector<MetricColumn>& metric_columns() {
  using M = sim::EpisodeMetrics;
  static const std::vector<MetricColumn> columns = {
      {"collision", true, [](const M& m) { return m.collision ? 1.0 : 0.0; }},
      {"at_fault_collision", true, [](const M& m) { return m.at_fault_collision ? 1.0 : 0.0; }},
      {"safety_violation", true, [](const M& m) { return m.safety_violation ? 1.0 : 0.0; }},
      {"min_distance_m", false, [](const M& m) { return m.min_distance_m; }},
      {"min_ttc_s", false, [](const M& m) { return m.min_ttc_s; }},
      {"max_abs_beta_rad", false, [](const M& m) { return m.max_abs_beta_rad; }},
      {"max_abs_yaw_rate_radps", false, [](const M& m) { return m.max_abs_yaw_rate_radps; }},
      {"comfort_heading_rate_sq", false, [](const M& m) { return m.comfort_heading_rate_sq; }},
      {"max_abs_lat_accel_mps2", false, [](const M& m) { return m.max_abs_lat_accel_mps2; }},
      {"max_abs_lat_jerk_mps3", false, [](const M& m) { return m.max_abs_lat_jerk_mps3; }},
      {"rms_tracking_error_m", false, [](const M& m) { return m.rms_tracking_error_m; }},
      {"lane_change_completed", true, [](const M& m) { return m.lane_change_completed ? 1.0 : 0.0; }},
      {"lane_change_time_s", false, [](const M& m) { return m.lane_change_time_s; }},
      {"mpc_fallbacks", false, [](const M& m) { return m.mpc_fallbacks; }},
      {"planner_fallbacks", false, [](const M& m) { return m.planner_fallbacks; }},
      {"prediction_fallbacks", false, [](const M& m) { return m.prediction_fallbacks; }},
      {"mean_solve_time_s", false, [](const M& m) { return m.mean_solve_time_s; }},
  };
  return columns;
}

std::string format_value(double v, const char* fmt) {
  if (!std::isfinite(v)) {
    return "";
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

std::string metrics_csv(const std::vector<MetricRow>& rows) {
  std::string csv = "episode,variant,speed_class,status";
  for (const auto& c : metric_columns()) {
    csv += std::string(",") + c.name;
  }
  csv += "\n";
  for (const MetricRow& r : rows) {
    csv += std::to_string(r.episode) + "," + r.variant + "," + r.speed_class + "," + r.status;
    for (const auto& c : metric_columns()) {
      const double v = c.get(r.m);
      csv += ",";
      if (r.status == "ok") {
        csv += c.rate ? format_value(v, "%.0f") : format_value(v, "%.6g");
      }
    }
    csv += "\n";
  }
  return csv;
}

// ---- the summary -------------------------------------------------------------------------------------------

std::string cell(const Estimate& e, bool rate) {
  if (e.n == 0 || !std::isfinite(e.value)) {
    return "–";
  }
  char buf[96];
  if (rate) {
    std::snprintf(buf, sizeof buf, "%.1f %% [%.1f, %.1f]", 100.0 * e.value, 100.0 * e.low, 100.0 * e.high);
  } else {
    std::snprintf(buf, sizeof buf, "%.4g [%.4g, %.4g]", e.value, e.low, e.high);
  }
  return buf;
}

std::string summary_markdown(const std::vector<MetricRow>& rows, const std::vector<std::string>& variants,
                             const std::vector<std::string>& classes, const std::string& reference, int resamples,
                             unsigned long long seed) {
  std::string md;
  std::vector<std::string> groups = classes;
  if (classes.size() > 1) {
    groups.emplace_back("all");
  }
  const auto& columns = metric_columns();
  for (const std::string& group : groups) {
    auto in_group = [&](const MetricRow& r) { return group == "all" || r.speed_class == group; };
    md += "## Speed class: " + group + "\n\n";
    // Per variant: rates with Wilson intervals, means with bootstrap intervals.
    md += "| metric |";
    std::string rule = "|---|";
    for (const auto& v : variants) {
      md += " " + v + " |";
      rule += "---|";
    }
    md += "\n" + rule + "\n| episodes (ok / failed) |";
    for (const auto& v : variants) {
      int ok = 0;
      int failed = 0;
      for (const auto& r : rows) {
        if (r.variant == v && in_group(r)) {
          (r.status == "ok" ? ok : failed)++;
        }
      }
      md += " " + std::to_string(ok) + " / " + std::to_string(failed) + " |";
    }
    md += "\n";
    for (std::size_t c = 0; c < columns.size(); ++c) {
      md += std::string("| ") + columns[c].name + " |";
      for (std::size_t vi = 0; vi < variants.size(); ++vi) {
        std::vector<double> values;
        for (const auto& r : rows) {
          if (r.variant == variants[vi] && in_group(r) && r.status == "ok") {
            values.push_back(columns[c].get(r.m));
          }
        }
        Estimate e;
        if (columns[c].rate) {
          int successes = 0;
          for (double x : values) {
            successes += x > 0.5 ? 1 : 0;
          }
          e = wilson_interval(successes, static_cast<int>(values.size()));
        } else {
          e = bootstrap_mean(values, resamples, seed + 1000 * c + vi);
        }
        md += " " + cell(e, columns[c].rate) + " |";
      }
      md += "\n";
    }
    // Paired differences (variant − reference) over the episodes both ran successfully.
    std::vector<std::string> others;
    std::copy_if(variants.begin(), variants.end(), std::back_inserter(others),
                 [&](const std::string& v) { return v != reference; });
    if (std::find(variants.begin(), variants.end(), reference) != variants.end() && !others.empty()) {
      md += "\nPaired differences against `" + reference + "` (mean of per-episode differences, bootstrap 95 %):\n\n";
      md += "| metric |";
      std::string diff_rule = "|---|";
      for (const auto& v : others) {
        md += " " + v + " − " + reference + " |";
        diff_rule += "---|";
      }
      md += "\n" + diff_rule + "\n";
      std::map<std::pair<std::string, int>, const MetricRow*> by_key;
      for (const auto& r : rows) {
        if (in_group(r) && r.status == "ok") {
          by_key[{r.variant, r.episode}] = &r;
        }
      }
      for (std::size_t c = 0; c < columns.size(); ++c) {
        md += std::string("| ") + columns[c].name + " |";
        for (std::size_t vi = 0; vi < others.size(); ++vi) {
          std::vector<double> diffs;
          for (const auto& [key, row] : by_key) {
            if (key.first != others[vi]) {
              continue;
            }
            const auto ref = by_key.find({reference, key.second});
            if (ref != by_key.end()) {
              diffs.push_back(columns[c].get(row->m) - columns[c].get(ref->second->m));
            }
          }
          Estimate e = bootstrap_mean(diffs, resamples, seed + 7919 * (c + 1) + vi);
          md += " " +
                (columns[c].rate && e.n > 0 && std::isfinite(e.value)
                     ? format_value(100.0 * e.value, "%+.1f") + " pp [" + format_value(100.0 * e.low, "%+.1f") + ", " +
                           format_value(100.0 * e.high, "%+.1f") + "]"
                     : cell(e, false)) +
                " (n " + std::to_string(e.n) + ") |";
        }
        md += "\n";
      }
    }
    md += "\n";
  }
  return md;
}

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

// What the experiment's tables need, as its manifest records it (so merged shards can be summarised
// without the config).
struct ExperimentInfo {
  std::string config_hash;
  unsigned long long seed = 0;
  int episodes_requested = 0;
  int shard_index = 0;
  int shard_count = 0;
  std::vector<std::string> variants;
  std::string reference_variant;
  std::vector<ScenarioSpec> scenarios;  // sumocfg holds the file name only
  int bootstrap_resamples = 2000;
  unsigned long long bootstrap_seed = 1;
  std::string sumo_version;
};

json info_json(const ExperimentInfo& info, const std::vector<MetricRow>& rows) {
  json j;
  j["format"] = "iaplan-experiment";
  j["version"] = 1;
  j["command"] = "experiment";
  j["config_hash"] = info.config_hash;
  j["seed"] = info.seed;
  j["episodes_requested"] = info.episodes_requested;
  if (info.shard_count > 0) {
    j["shard"] = {{"index", info.shard_index}, {"count", info.shard_count}};
  }
  j["variants"] = info.variants;
  j["reference_variant"] = info.reference_variant;
  json sc = json::array();
  for (const auto& s : info.scenarios) {
    sc.push_back({{"speed_class", s.speed_class}, {"scenario", s.sumocfg}});
  }
  j["scenarios"] = sc;
  j["bootstrap"] = {{"resamples", info.bootstrap_resamples}, {"seed", info.bootstrap_seed}};
  j["sumo_version"] = info.sumo_version;
  json tasks = json::array();
  int ok = 0;
  for (const auto& r : rows) {
    ok += r.status == "ok" ? 1 : 0;
    tasks.push_back(
        {{"episode", r.episode}, {"variant", r.variant}, {"speed_class", r.speed_class}, {"status", r.status}});
  }
  j["tasks_ok"] = ok;
  j["tasks_failed"] = static_cast<int>(rows.size()) - ok;
  j["tasks"] = tasks;
  return j;
}

ExperimentInfo read_info(const fs::path& dir) {
  const fs::path path = dir / "manifest.json";
  ExperimentInfo info;
  try {
    const json j = json::parse(read_file(path));
    if (j.value("format", "") != "iaplan-experiment") {
      throw InputError(path.string() + ": not an experiment manifest (format '" + j.value("format", "") + "')");
    }
    info.config_hash = j.at("config_hash").get<std::string>();
    info.seed = j.at("seed").get<unsigned long long>();
    info.episodes_requested = j.at("episodes_requested").get<int>();
    if (j.contains("shard")) {
      info.shard_index = j["shard"].at("index").get<int>();
      info.shard_count = j["shard"].at("count").get<int>();
    }
    info.variants = j.at("variants").get<std::vector<std::string>>();
    info.reference_variant = j.at("reference_variant").get<std::string>();
    for (const auto& s : j.at("scenarios")) {
      info.scenarios.push_back({s.at("speed_class").get<std::string>(), s.at("scenario").get<std::string>()});
    }
    info.bootstrap_resamples = j.at("bootstrap").at("resamples").get<int>();
    info.bootstrap_seed = j.at("bootstrap").at("seed").get<unsigned long long>();
    info.sumo_version = j.at("sumo_version").get<std::string>();
  } catch (const json::exception& e) {
    throw InputError(path.string() + ": malformed experiment manifest (" + std::string(e.what()) + ")");
  }
  return info;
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
    check_same_run(identity, experiment_identity(read_info(out)), out / "manifest.json", "--resume");
  } else if (!resume && !overwrite && (finished || has_progress(out))) {
    throw InputError("output directory '" + out.string() + "' already holds " +
                     (finished ? "an experiment (manifest.json)" : "an interrupted experiment (progress.json)") +
                     ": pass --resume to continue it" + (finished ? " (redoes its failed runs)" : "") +
                     ", --overwrite to replace it, or choose another --out");
  }
  write_progress(out, identity);
}

// Rows of every (episode, variant) in episode order, from the run manifests under `out`.
std::vector<MetricRow> collect_rows(const fs::path& out, const ExperimentInfo& info) {
  std::map<std::pair<int, int>, MetricRow> rows;  // (episode, variant index)
  for (const ScenarioSpec& s : info.scenarios) {
    for (std::size_t v = 0; v < info.variants.size(); ++v) {
      const fs::path dir = run_dir(out, s.speed_class, info.variants[v]);
      if (!fs::exists(dir / "manifest.json")) {
        continue;
      }
      for (const auto& e : data::Manifest::read(dir).episodes) {
        MetricRow r;
        r.episode = e.index;
        r.variant = info.variants[v];
        r.speed_class = s.speed_class;
        r.status = e.status;
        if (e.summary.contains("metrics")) {
          r.m = metrics_from_json(e.summary["metrics"]);
        }
        rows[{e.index, static_cast<int>(v)}] = r;
      }
    }
  }
  std::vector<MetricRow> out_rows;
  for (auto& [key, r] : rows) {
    out_rows.push_back(std::move(r));
  }
  return out_rows;
}

// metrics.csv, summary.md and the experiment manifest from the run directories. Returns the summary.
std::string write_tables(const fs::path& out, const ExperimentInfo& info) {
  const std::vector<MetricRow> rows = collect_rows(out, info);
  std::vector<std::string> classes;
  for (const auto& s : info.scenarios) {
    if (std::find(classes.begin(), classes.end(), s.speed_class) == classes.end()) {
      classes.push_back(s.speed_class);
    }
  }
  std::string scope = std::to_string(info.episodes_requested) + " paired encounters";
  if (info.shard_count > 0) {
    scope += " (this is shard " + std::to_string(info.shard_index) + "/" + std::to_string(info.shard_count) +
             "; merge the shards with iaplan merge)";
  }
  std::string md = "# Experiment summary\n\n" + scope + ", seed " + std::to_string(info.seed) + ", config hash " +
                   info.config_hash + ". Rates: Wilson 95 % intervals; means: percentile bootstrap 95 % intervals (" +
                   std::to_string(info.bootstrap_resamples) +
                   " resamples). Metric definitions: docs/experiments.md.\n\n" +
                   summary_markdown(rows, info.variants, classes, info.reference_variant, info.bootstrap_resamples,
                                    info.bootstrap_seed);
  write_file_atomic(out / "metrics.csv", metrics_csv(rows));
  write_file_atomic(out / "summary.md", md);
  write_file_atomic(out / "manifest.json", info_json(info, rows).dump(1) + "\n");
  return md;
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
      const fs::path dir = run_dir(out, scenarios[s].speed_class, variants[v]);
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
    const fs::path dir = run_dir(out, scenarios[static_cast<std::size_t>(s)].speed_class, variants[v]);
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
      const fs::path dir = run_dir(out, scenarios[s].speed_class, variants[v]);
      write_file_atomic(dir / "manifest.json",
                        assemble_manifest(run_info_of(s, v), indices, dir, lost_here, counts).to_json());
      finish_run_dir(dir);
      summary.ok += counts.ok;
      summary.failed += counts.failed;
    }
  }
  summary.summary_markdown = write_tables(out, info);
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
    infos.push_back(read_info(dir));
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
        parts.push_back(run_dir(dir, s.speed_class, v));
      }
      data::merge_runs(parts, run_dir(out, s.speed_class, v));
    }
  }
  ExperimentInfo merged = first;
  merged.shard_index = 0;
  merged.shard_count = 0;
  write_tables(out, merged);
}

}  // namespace iaplan::app
