#include "experiment/experiment_tables.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/common/statistics.hpp"
#include "iaplan/experiment/episode_runner.hpp"
#include "iaplan/experiment/metric_fields.hpp"
#include "iaplan/data/run_output.hpp"
#include "iaplan/runs/resume.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>

namespace iaplan::experiment {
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
  for (const MetricField& c : metric_fields()) {
    csv += std::string(",") + c.name;
  }
  csv += "\n";
  for (const MetricRow& r : rows) {
    csv += std::to_string(r.episode) + "," + r.variant + "," + r.speed_class + "," + r.status;
    for (const MetricField& c : metric_fields()) {
      const double v = c.get(r.m);
      csv += ",";
      if (r.status == "ok") {
        csv += c.kind == MetricField::Kind::kQuantity ? format_value(v, "%.6g") : format_value(v, "%.0f");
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

// One row per summarised metric, one column per variant: rates with Wilson intervals, means with bootstrap
// intervals, over the group's successful runs.
std::string variant_table(const std::vector<const MetricRow*>& rows, const std::vector<std::string>& variants,
                          int resamples, unsigned long long seed) {
  std::string md = "| metric |";
  std::string rule = "|---|";
  for (const auto& v : variants) {
    md += " " + v + " |";
    rule += "---|";
  }
  md += "\n" + rule + "\n| episodes (ok / failed) |";
  for (const auto& v : variants) {
    int ok = 0;
    int failed = 0;
    for (const MetricRow* r : rows) {
      if (r->variant == v) {
        (r->status == "ok" ? ok : failed)++;
      }
    }
    md += " " + std::to_string(ok) + " / " + std::to_string(failed) + " |";
  }
  md += "\n";
  const auto& columns = metric_fields();
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (!columns[c].in_summary) {
      continue;
    }
    md += std::string("| ") + columns[c].name + " |";
    for (std::size_t vi = 0; vi < variants.size(); ++vi) {
      std::vector<double> values;
      for (const MetricRow* r : rows) {
        if (r->variant == variants[vi] && r->status == "ok") {
          values.push_back(columns[c].get(r->m));
        }
      }
      Estimate e;
      if (columns[c].rate()) {
        const auto successes = std::count_if(values.begin(), values.end(), [](double x) { return x > 0.5; });
        e = wilson_interval(static_cast<int>(successes), static_cast<int>(values.size()));
      } else {
        e = bootstrap_mean(values, resamples, seed + 1000 * c + vi);
      }
      md += " " + cell(e, columns[c].rate()) + " |";
    }
    md += "\n";
  }
  return md;
}

// Paired differences (variant − reference) of every summarised metric over the episodes both ran
// successfully; empty without the reference or another variant.
std::string paired_differences(const std::vector<const MetricRow*>& rows, const std::vector<std::string>& variants,
                               const std::string& reference, int resamples, unsigned long long seed) {
  std::vector<std::string> others;
  std::copy_if(variants.begin(), variants.end(), std::back_inserter(others),
               [&](const std::string& v) { return v != reference; });
  if (std::find(variants.begin(), variants.end(), reference) == variants.end() || others.empty()) {
    return "";
  }
  std::string md =
      "\nPaired differences against `" + reference + "` (mean of per-episode differences, bootstrap 95 %):\n\n";
  md += "| metric |";
  std::string rule = "|---|";
  for (const auto& v : others) {
    md += " " + v + " − " + reference + " |";
    rule += "---|";
  }
  md += "\n" + rule + "\n";
  std::map<std::pair<std::string, int>, const MetricRow*> by_key;
  for (const MetricRow* r : rows) {
    if (r->status == "ok") {
      by_key[{r->variant, r->episode}] = r;
    }
  }
  const auto& columns = metric_fields();
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (!columns[c].in_summary) {
      continue;
    }
    md += std::string("| ") + columns[c].name + " |";
    for (std::size_t vi = 0; vi < others.size(); ++vi) {
      std::vector<double> diffs;
      for (const auto& [key, row] : by_key) {
        const auto ref = by_key.find({reference, key.second});
        if (key.first == others[vi] && ref != by_key.end()) {
          diffs.push_back(columns[c].get(row->m) - columns[c].get(ref->second->m));
        }
      }
      const Estimate e = bootstrap_mean(diffs, resamples, seed + 7919 * (c + 1) + vi);
      md += " " +
            (columns[c].rate() && e.n > 0 && std::isfinite(e.value)
                 ? format_value(100.0 * e.value, "%+.1f") + " pp [" + format_value(100.0 * e.low, "%+.1f") + ", " +
                       format_value(100.0 * e.high, "%+.1f") + "]"
                 : cell(e, false)) +
            " (n " + std::to_string(e.n) + ") |";
    }
    md += "\n";
  }
  return md;
}

// Every road departure of the group: which run, when and where (they count as crashes in the tables above).
std::string road_departures(const std::vector<const MetricRow*>& rows) {
  std::string md;
  for (const MetricRow* r : rows) {
    if (r->status != "ok" || !r->m.road_departure) {
      continue;
    }
    char line[200];
    std::snprintf(line, sizeof line, "| %d | %s | %.1f | %.2f | %.2f | %.2f |\n", r->episode, r->variant.c_str(),
                  r->m.road_departure_time_s, r->m.road_departure_x_m, r->m.road_departure_y_m,
                  r->m.road_departure_d_m);
    md += line;
  }
  if (md.empty()) {
    return "";
  }
  return "\nRoad departures (the AV's centre left the road; counted in `crash`):\n\n"
         "| episode | variant | t [s] | x [m] | y [m] | d [m] |\n|---|---|---|---|---|---|\n" +
         md;
}

// A field's value as a table cell: a rate as "events (percent)", a mean with 3 significant digits.
std::string overview_cell(const MetricField& field, const std::vector<const MetricRow*>& ok) {
  double sum = 0.0;
  int n = 0;
  for (const MetricRow* r : ok) {
    const double v = field.get(r->m);
    if (std::isfinite(v)) {
      sum += field.rate() ? (v > 0.5 ? 1.0 : 0.0) : v;
      ++n;
    }
  }
  if (n == 0) {
    return "–";
  }
  char buf[64];
  if (field.rate()) {
    std::snprintf(buf, sizeof buf, "%d (%.1f %%)", static_cast<int>(sum), 100.0 * sum / n);
  } else {
    std::snprintf(buf, sizeof buf, "%.3g", sum / n);
  }
  return buf;
}

// With more than two roads (a road set), one short table first: a row per road and variant with the outcomes
// that the targets are stated in, then the pooled rows ("all"). The full tables per road follow.
std::string road_overview(const std::vector<MetricRow>& rows, const std::vector<std::string>& variants,
                          const std::vector<std::string>& groups) {
  static const char* const kNames[] = {
      "collision",     "safety_violation",   "road_departure",       "lane_change_completed",
      "merge_success", "lane_change_time_s", "imposed_hard_braking", "min_distance_m"};
  std::vector<const MetricField*> fields;
  for (const char* name : kNames) {
    for (const MetricField& f : metric_fields()) {
      if (std::string(f.name) == name) {
        fields.push_back(&f);
      }
    }
  }
  std::string md =
      "## Per road\n\nRates as events (share of the runs that ran), means over the runs that ran.\n\n"
      "| road | variant | ok / failed |";
  std::string rule = "|---|---|---|";
  for (const MetricField* f : fields) {
    md += std::string(" ") + f->name + " |";
    rule += "---|";
  }
  md += "\n" + rule + "\n";
  for (const std::string& group : groups) {
    for (const std::string& v : variants) {
      std::vector<const MetricRow*> ok;
      int failed = 0;
      for (const MetricRow& r : rows) {
        if ((group == "all" || r.speed_class == group) && r.variant == v) {
          if (r.status == "ok") {
            ok.push_back(&r);
          } else {
            ++failed;
          }
        }
      }
      md += "| " + group + " | " + v + " | " + std::to_string(ok.size()) + " / " + std::to_string(failed) + " |";
      for (const MetricField* f : fields) {
        md += " " + overview_cell(*f, ok) + " |";
      }
      md += "\n";
    }
  }
  return md + "\n";
}

std::string summary_markdown(const std::vector<MetricRow>& rows, const std::vector<std::string>& variants,
                             const std::vector<std::string>& classes, const std::string& reference, int resamples,
                             unsigned long long seed) {
  std::vector<std::string> groups = classes;
  if (classes.size() > 1) {
    groups.emplace_back("all");
  }
  std::string md = classes.size() > 2 ? road_overview(rows, variants, groups) : "";
  for (const std::string& group : groups) {
    std::vector<const MetricRow*> in_group;
    for (const MetricRow& r : rows) {
      if (group == "all" || r.speed_class == group) {
        in_group.push_back(&r);
      }
    }
    md += "## Speed class: " + group + "\n\n";
    md += variant_table(in_group, variants, resamples, seed);
    md += paired_differences(in_group, variants, reference, resamples, seed);
    md += road_departures(in_group);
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

// DIR/timing.csv from the runs' timing files: the wall times of every (episode, variant), machine-dependent and
// apart from the results (DESIGN.md §14).
void write_timing_table(const fs::path& out, const std::vector<MetricRow>& rows) {
  std::string csv = "episode,variant,speed_class,wall_s,policy_s,mpc_solves,mpc_mean_solve_ms,mpc_max_solve_ms\n";
  for (const MetricRow& r : rows) {
    const fs::path file =
        experiment_run_dir(out, r.speed_class, r.variant) / "timing" / (runs::episode_name(r.episode) + ".json");
    if (!fs::exists(file)) {
      continue;
    }
    const json t = json::parse(read_file(file), nullptr, false);
    if (!t.is_object()) {
      continue;
    }
    const int solves = t.value("mpc_solves", 0);
    char line[256];
    std::snprintf(line, sizeof line, "%d,%s,%s,%.4f,%.4f,%d,%.4f,%.4f\n", r.episode, r.variant.c_str(),
                  r.speed_class.c_str(), t.value("wall_s", 0.0), t.value("policy_s", 0.0), solves,
                  solves > 0 ? 1e3 * t.value("mpc_solve_s", 0.0) / solves : 0.0, 1e3 * t.value("mpc_max_solve_s", 0.0));
    csv += line;
  }
  write_file_atomic(out / "timing.csv", csv);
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
  write_timing_table(out, rows);
  write_file_atomic(out / "summary.md", md);
  write_file_atomic(out / "manifest.json", info_json(info, rows).dump(1) + "\n");
  return md;
}

}  // namespace iaplan::experiment
