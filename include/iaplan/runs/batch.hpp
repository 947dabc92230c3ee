#pragma once
// The batch engine: the episodes of a run (or of one shard of it) by a pool of worker processes (libsumo: one
// simulation per process, not thread-safe), with progress on stderr, resume after a stop and a manifest at the
// end. It knows no model and no simulation: what an episode is and writes comes from the caller (for the
// closed loop, iaplan/experiment/episode_runner.hpp).

#include "iaplan/data/run_output.hpp"

#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace iaplan::runs {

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

/// The episode indices a batch with `options` runs: only_episode, or the shard's.
std::vector<int> batch_indices(const BatchOptions& options);

/// Records (atomically, OUT/.parts/<episode>.json) that episode `entry` is complete: called by an episode after
/// its own files are written. The manifest is assembled from these.
void write_part(const std::filesystem::path& out, const data::EpisodeEntry& entry);

/// The run manifest of `indices` from the part files that the episodes left in `out` (and removes them);
/// `lost[k]` is why task k (indices[k]) has no part file.
data::Manifest assemble_manifest(const data::RunInfo& info, const std::vector<int>& indices,
                                 const std::filesystem::path& out, const std::map<int, std::string>& lost,
                                 BatchSummary& summary);

/// The indices not in `done`, in order.
std::vector<int> remaining(const std::vector<int>& indices, const std::set<int>& done);

/// Throws std::runtime_error when the pool stopped because a worker could not finish its task (an output
/// that cannot be written, say), naming it and saying that finished episodes are kept for --resume.
void throw_on_task_error(const std::vector<int>& task_errors, const std::string& out);

/// What a batch runs: `run_episode(index)` runs episode `index`, writes its files and its part (write_part)
/// under the run directory and returns whether it is ok; it must not throw for the episode's own failure.
/// `on_ready`, if given, is called once the run directory is prepared, before any episode starts.
struct BatchWork {
  std::function<bool(int index)> run_episode;
  std::function<void(const std::filesystem::path& out)> on_ready;
};

/// Runs the episodes of `options` (batch_indices) in worker processes and writes OUT/manifest.json from their
/// parts. A resumed run keeps the episodes already complete (iaplan/runs/resume.hpp). On SIGINT/SIGTERM the
/// workers stop, the finished episodes stay recorded and the summary says so (stop_signal); no manifest is
/// written.
BatchSummary run_batch(const data::RunInfo& info, const BatchOptions& options, const BatchWork& work);

/// The line that tells the user how a stopped run continues: the command line of this process with
/// --resume (and without --overwrite).
std::string resume_hint();

/// Records this process's command line for resume_hint (main()).
void set_command_line(int argc, char** argv);

}  // namespace iaplan::runs
