#pragma once
// Batch runs of episodes by a pool of worker processes (libsumo: one simulation per process, not
// thread-safe), with progress on stderr and a manifest at the end.

#include "app/app_config.hpp"
#include "iaplan/data/run_output.hpp"
#include "iaplan/sim/episode.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace iaplan::app {

struct BatchOptions {
  std::string out_dir;
  int episodes = 1;
  int jobs = 1;
  int shard_index = 0;  ///< 1-based; 0: not sharded
  int shard_count = 0;
  bool overwrite = false;
  bool resume = false;  ///< continue the run in out_dir (iaplan/runs/resume.hpp)
  bool progress = true;
  std::string command = "generate";
  int only_episode = -1;  ///< ≥ 0: run just this episode index (simulate --episode)
};

struct BatchSummary {
  int ok = 0;
  int failed = 0;
  int kept = 0;  ///< episodes a resumed run found complete and kept
  double wall_s = 0.0;
  int stop_signal = 0;  ///< the SIGINT/SIGTERM that interrupted the run (no manifest written), else 0
  int total = 0;        ///< episodes of this run (shard)
  int finished = 0;     ///< episodes complete when it was interrupted
};

/// Parses "i/N" (1 <= i <= N). Throws InputError naming the value otherwise.
void parse_shard(const std::string& text, int& index, int& count);

/// The episode indices of shard i/N (index % N == i − 1) of `episodes`; all of them when count is 0.
std::vector<int> shard_indices(int episodes, int shard_index, int shard_count);

/// The manifest's summary of one episode (with the AV's metrics when `av_metrics`).
nlohmann::json summarize(const sim::EpisodeResult& result, bool av_metrics);

/// The run manifest of `indices` from the part files that run_and_write left in `out` (and removes them);
/// `lost[k]` is why task k (indices[k]) has no part file.
data::Manifest assemble_manifest(const data::RunInfo& info, const std::vector<int>& indices,
                                 const std::filesystem::path& out, const std::map<int, std::string>& lost,
                                 BatchSummary& summary);

/// An episode's wall times as OUT/timing/<episode>.json stores them (machine-dependent; never read back by a
/// run, and left out of checksums, manifests and tables).
nlohmann::json timing_json(const sim::EpisodeTiming& timing);

/// Runs one episode with `policy` (null: the config's default for the mode) and writes its CSV, its
/// prediction log (when the policy logged predictions) and its manifest part file under `out`. Never throws
/// for an episode failure.
sim::EpisodeResult run_and_write(const AppConfig& config, sim::AvPolicy* policy, int index,
                                 const std::filesystem::path& out);

/// The run's provenance as its manifest records it.
data::RunInfo run_info(const AppConfig& config, const BatchOptions& options);

/// The indices not in `done`, in order.
std::vector<int> remaining(const std::vector<int>& indices, const std::set<int>& done);

/// Throws std::runtime_error when the pool stopped because a worker could not finish its task (an output
/// that cannot be written, say), naming it and saying that finished episodes are kept for --resume.
void throw_on_task_error(const std::vector<int>& task_errors, const std::string& out);

/// Runs the episodes of this shard with the config's policy and writes OUT/ (see data/run_output.hpp). On
/// SIGINT/SIGTERM the workers stop, the finished episodes stay recorded (iaplan/runs/resume.hpp) and the summary
/// says so (stop_signal); no manifest is written.
BatchSummary run_batch(const AppConfig& config, const BatchOptions& options);

/// The line that tells the user how a stopped run continues: the command line of this process with
/// --resume (and without --overwrite).
std::string resume_hint();

/// Records this process's command line for resume_hint (main()).
void set_command_line(int argc, char** argv);

}  // namespace iaplan::app
