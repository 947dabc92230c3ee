#pragma once
// Closed-loop episodes as the batch engine's work (iaplan/runs/batch.hpp): one episode of a config with its
// AV policy, its files under the run directory, and the manifest's summary of it.

#include "iaplan/data/run_output.hpp"
#include "iaplan/experiment/app_config.hpp"
#include "iaplan/runs/batch.hpp"
#include "iaplan/sim/episode.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>

namespace iaplan::experiment {

/// The manifest's summary of one episode (with the AV's metrics when `av_metrics`).
nlohmann::json summarize(const sim::EpisodeResult& result, bool av_metrics);

/// An episode's wall times as OUT/timing/<episode>.json stores them (machine-dependent; never read back by a
/// run, and left out of checksums, manifests and tables).
nlohmann::json timing_json(const sim::EpisodeTiming& timing);

/// Runs one episode with `policy` (null: the config's default for the mode) and writes its CSV, its
/// prediction log (when the policy logged predictions) and its manifest part file under `out`. Never throws
/// for an episode failure.
sim::EpisodeResult run_and_write(const AppConfig& config, sim::AvPolicy* policy, int index,
                                 const std::filesystem::path& out);

/// The run's provenance as its manifest records it.
data::RunInfo run_info(const AppConfig& config, const runs::BatchOptions& options);

/// Runs the episodes of this shard with the config's policy and writes OUT/ (see data/run_output.hpp) through
/// runs::run_batch. The scenario is checked and the policy's models are loaded once, before any worker starts.
runs::BatchSummary run_episodes(const AppConfig& config, const runs::BatchOptions& options);

}  // namespace iaplan::experiment
