#pragma once
// A run's output directory (DESIGN.md §10):
//   OUT/manifest.json           run provenance and per-episode status + checksum
//   OUT/road.json               the road geometry the episodes ran on
//   OUT/episodes/<episode>.csv  one log per episode
//   OUT/fcd/<episode>.xml       optional SUMO FCD output
//   OUT/timing/<episode>.json   wall times (machine-dependent: outside checksums, manifests and comparisons)
// Every file is written under a temporary name and renamed when complete. A sharded run's manifest carries
// its shard; merging all shards gives byte for byte what the unsharded run writes.

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace iaplan::data {

struct RunInfo {
  std::string command;  ///< simulate or generate
  std::string config_hash;
  std::string scenario;  ///< scenario file name (without directories)
  std::string mode;      ///< av_hdv or hdv_hdv
  std::string policy;    ///< who drove the AV (av_hdv: scripted, pipeline, sumo_driver); empty in hdv_hdv
  std::string sumo_version;
  unsigned long long seed = 0;
  int episodes_requested = 0;
  int shard_index = 0;  ///< 1-based; 0 when the run is not sharded
  int shard_count = 0;
};

struct EpisodeEntry {
  int index = 0;
  std::string name;
  std::string status;    ///< "ok" or "failed"
  std::string reason;    ///< why it failed
  std::string checksum;  ///< FNV-1a of the episode CSV
  nlohmann::json summary = nlohmann::json::object();
};

struct Manifest {
  RunInfo info;
  std::vector<EpisodeEntry> episodes;  ///< sorted by index

  std::string to_json() const;
  /// Reads OUT/manifest.json; InputError naming the file on anything malformed.
  static Manifest read(const std::filesystem::path& run_dir);
  /// Parses manifest.json text (`name` stands for the file in messages). Throws InputError naming the key,
  /// the episode and what was expected; episode names must be plain file names (no '/', not starting with
  /// '.'), so a manifest cannot make a reader or `merge` reach outside its run directory.
  static Manifest parse(const std::string& text, const std::string& name);
};

/// Path of an episode's CSV inside a run directory.
std::filesystem::path episode_csv_path(const std::filesystem::path& run_dir, const std::string& name);

/// Merges shard directories into `out`: checks that they come from the same config, seed, scenario and
/// SUMO version, that the shards are disjoint and complete (1/N ... N/N), copies the episode files and
/// writes the manifest of the unsharded run. Throws InputError naming the offending directory.
void merge_runs(const std::vector<std::filesystem::path>& inputs, const std::filesystem::path& out);

}  // namespace iaplan::data
