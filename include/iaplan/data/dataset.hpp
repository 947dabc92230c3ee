#pragma once
// Sliding-window predictor datasets built from episode logs (format: docs/dataset_format.md).

#include "iaplan/common/episode_log.hpp"
#include "iaplan/common/road.hpp"

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace iaplan::data {

struct DatasetOptions {
  double stride_s = 0.2;        ///< time between consecutive windows of one episode
  bool include_failed = false;  ///< also use episodes whose status is "failed"
  /// Only the episodes whose manifest summary has every one of these (key, value) pairs (`--where KEY=VALUE`,
  /// e.g. relation=leader of import-ngsim --mode all, kind=cut_in of a SUMO run). A string entry matches
  /// its text, a number or boolean its JSON text ("1", "true"). Empty: every episode.
  std::vector<std::pair<std::string, std::string>> where;
};

struct DatasetStats {
  int episodes_used = 0;
  int episodes_skipped = 0;   ///< failed, or too short for one window
  int episodes_filtered = 0;  ///< left out by `where`
  long long samples = 0;
};

/// Parses "KEY=VALUE" (both non-empty). Throws InputError naming `option` and the text otherwise.
std::pair<std::string, std::string> parse_where(const std::string& text, const std::string& option);

/// Reads every episode of the run directory `logs` (manifest.json, road.json, episodes/*.csv) and writes
/// `out/meta.json` and `out/samples.f32`. The ego is the vehicle with id "ego" (else the one AV-role
/// vehicle), the target the vehicle "target" (else the one HDV-role vehicle). Throws InputError naming the
/// file on unusable input.
DatasetStats build_dataset(const std::filesystem::path& logs, const std::filesystem::path& out,
                           const DatasetOptions& options);

/// The same over several run directories (e.g. one per speed class or road), in the order given: every run
/// has its own road.json; episode names become "<k>/<name>" (k = 1-based position of the run) so that
/// episodes stay distinct for the split by episode, and `source_logs` lists the runs. One run gives exactly
/// what build_dataset(logs, ...) gives.
DatasetStats build_dataset(const std::vector<std::filesystem::path>& logs, const std::filesystem::path& out,
                           const DatasetOptions& options);

/// Floats per sample record.
int dataset_record_floats();

/// The part of build_dataset that reads no files: the sliding windows of one episode's log `rows` (as
/// parse_episode_csv returns them) on `road`, appended to `records` (layout::kRecordFloats floats each, meta
/// ordinal `ordinal`). Returns the number of windows. Throws InputError naming `name` when the ego and target
/// cannot be told apart or a vehicle has two rows in one 0.1 s step. Work and memory are bounded by the
/// number of rows, whatever the time stamps.
long long append_episode_windows(const std::vector<VehicleRecord>& rows, const RoadGeometry& road,
                                 const DatasetOptions& options, int ordinal, const std::string& name,
                                 std::vector<float>& records);

}  // namespace iaplan::data
