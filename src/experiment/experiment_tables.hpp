#pragma once
// The tables of an `iaplan experiment` directory (iaplan/experiment/experiment.hpp): metrics.csv (one row per episode
// and variant), summary.md (rates with Wilson intervals, means with bootstrap intervals, paired differences against the
// reference variant, per speed class) and the experiment manifest, all rebuilt from the run directories, so a merged
// set of shards gives the tables of the unsharded run.

#include "iaplan/experiment/experiment_config.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace iaplan::experiment {

/// What the experiment's tables need, as its manifest records it (so merged shards can be summarised
/// without the config).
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

/// DIR/runs/<speed class>/<variant>.
std::filesystem::path experiment_run_dir(const std::filesystem::path& out, const std::string& speed_class,
                                         const std::string& variant);

/// Reads DIR/manifest.json of an experiment; InputError naming the file if it is not one.
ExperimentInfo read_experiment_info(const std::filesystem::path& dir);

/// Writes metrics.csv, summary.md and the experiment manifest from the run directories under `out`;
/// returns summary.md.
std::string write_experiment_tables(const std::filesystem::path& out, const ExperimentInfo& info);

}  // namespace iaplan::experiment
