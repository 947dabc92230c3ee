#pragma once
// `iaplan experiment`: paired closed-loop experiments (issue: every encounter runs under every variant with
// the same seed). Layout of the output directory:
//   DIR/manifest.json                        the experiment: config hash, seed, variants, scenarios, tasks
//   DIR/runs/<speed_class>/<variant>/        an ordinary run directory per (speed class, variant):
//                                            manifest.json, road.json, episodes/, predictions/
//   DIR/metrics.csv                          one row per (episode, variant)
//   DIR/summary.md                           rates with Wilson intervals, means with bootstrap intervals and
//                                            paired differences against the reference variant, per variant
//                                            and speed class
// A variant is a config difference (policy, predictor, use_uncertainty), never a branch in the loop.

#include "iaplan/experiment/app_config.hpp"
#include "iaplan/experiment/experiment_config.hpp"

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace iaplan::experiment {

struct ExperimentOptions {
  std::string out_dir;
  int episodes = 1;
  int jobs = 1;
  int shard_index = 0;
  int shard_count = 0;
  bool overwrite = false;
  bool resume = false;  ///< continue the experiment in out_dir (iaplan/runs/resume.hpp)
  bool progress = true;
  std::vector<std::string> variants;  ///< empty: the config's list
  std::string scenario;               ///< non-empty: run every episode on this scenario
};

struct ExperimentSummary {
  int ok = 0;
  int failed = 0;
  double wall_s = 0.0;
  std::string summary_markdown;
  int stop_signal = 0;  ///< the SIGINT/SIGTERM that interrupted it (no tables written), else 0
  int total = 0;        ///< (episode, variant) runs of this experiment (shard)
  int finished = 0;     ///< runs complete when it was interrupted
};

/// Runs the experiment and writes DIR (see the file comment); on SIGINT/SIGTERM stops like run_batch. Throws InputError
/// for an unknown variant, a variant whose predictor is not configured, unusable model or calibration files, or a bad
/// scenario.
ExperimentSummary run_experiment(const AppConfig& config, const ExperimentOptions& options);

/// Merges the shard directories of one experiment into `out` (same config, seed, variants; shards
/// complete and disjoint): each (speed class, variant) run is merged, then the tables are rebuilt, giving
/// what the unsharded run writes.
void merge_experiments(const std::vector<std::filesystem::path>& inputs, const std::filesystem::path& out);

/// Whether `dir` holds an experiment (its manifest's format).
bool is_experiment_dir(const std::filesystem::path& dir);

}  // namespace iaplan::experiment
