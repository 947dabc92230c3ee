#include "app/experiment_tables.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/common/statistics.hpp"
#include "app/batch.hpp"
#include "iaplan/data/run_output.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>

namespace iaplan::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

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

// Rows of every (episode, variant) in episode order, from the run manifests under `out`.
std::vector<MetricRow> collect_rows(const fs::path& out, const ExperimentInfo& info) {
  std::map<std::pair<int, int>, MetricRow> rows;  // (episode, variant index)
  for (const ScenarioSpec& s : info.scenarios) {
    for (std::size_t v = 0; v < info.variants.size(); ++v) {
      const fs::path dir = experiment_run_dir(out, s.speed_class, info.variants[v]);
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

}  // namespace

fs::path experiment_run_dir(const fs::path& out, const std::string& speed_class, const std::string& variant) {
  return out / "runs" / speed_class / variant;
}

ExperimentInfo read_experiment_info(const fs::path& dir) {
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

// metrics.csv, summary.md and the experiment manifest from the run directories. Returns the summary.
std::string write_experiment_tables(const fs::path& out, const ExperimentInfo& info) {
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

}  // namespace iaplan::app
