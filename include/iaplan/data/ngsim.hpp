#pragma once
// `iaplan import-ngsim`: NGSIM vehicle-trajectory files (US-101 / I-80 / Lankershim / Peachtree layout) →
// episode logs in the project's CSV format: one episode per lane change (--mode lane-change: the lane-changing
// vehicle is the target HDV, its closest neighbour in the destination lane the "ego" with role AV), or every
// vehicle paired with its most relevant neighbour (--mode all); optionally split by vehicle into train,
// validation and test run directories. docs/ngsim_import.md lists what is approximated.

#include "iaplan/data/run_output.hpp"

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace iaplan::data {

struct NgsimImportOptions {
  double speed_limit_mps = 29.06;       ///< not in NGSIM; 65 mph (US-101, I-80) by default
  double history_s = 8.0;               ///< episode starts this long before the lane-change instant (clipped)
  double future_s = 7.0;                ///< and ends this long after it (clipped)
  double min_episode_s = 8.2;           ///< shorter overlaps of target and ego are skipped (3 s + 5 s + 1 step)
  double max_interpolated_gap_s = 0.5;  ///< missing frames up to this long are interpolated; longer gaps split
  double max_ego_distance_m = 60.0;     ///< the ego must be within this longitudinal distance at the lane change
  double settle_s = 1.0;                ///< lane must be held this long before and after a change (debounce)
  /// "lane-change": one episode per lane change; "all": every vehicle, cut where its relevant neighbour
  /// (the vehicle in the lane it moves towards, else its leader, else the nearest in an adjacent lane, else its
  /// follower) changes.
  std::string mode = "lane-change";
  double lateral_rate_threshold_mps = 0.25;  ///< "all": moving towards a lane above this causal lateral rate
  double min_segment_s = 1.0;                ///< "all": shorter runs of one neighbour are dropped
  /// Empty, or {train, validation, test} fractions: split by vehicle (seeded) into OUT/train, OUT/validation,
  /// OUT/test run directories and OUT/split.json.
  std::vector<double> split;
  std::uint64_t split_seed = 1;  ///< seed of the vehicle split
  /// Every other track present at a step within this longitudinal distance of the target gets a row with role
  /// BG (id "v<Vehicle_ID>", "v<Vehicle_ID>_<k>" for the k-th track of a Vehicle_ID split at gaps); 0: none
  /// (the episode CSVs and manifests are then those of the two-vehicle import, byte for byte).
  double neighbour_range_m = 60.0;
};

/// One NGSIM row in SI units, as read.
struct NgsimRow {
  std::int64_t vehicle_id = 0;
  std::int64_t global_time_ms = 0;
  double local_x_m = 0.0;  ///< lateral, from the left edge of the section, increasing to the right
  double local_y_m = 0.0;  ///< longitudinal, in the direction of travel
  double length_m = 0.0;
  double width_m = 0.0;
  double speed_mps = 0.0;
  double acceleration_mps2 = 0.0;
  int lane_id = 0;       ///< NGSIM lane (1 = leftmost)
  std::string location;  ///< "Location" column of the CSV form, empty otherwise
  int line = 0;          ///< line number in the input file
};

/// Reads either form (whitespace-separated without header, or comma-separated with the header line).
/// Throws InputError "FILE:LINE: ..." on a malformed row (wrong column count, non-numeric value, missing
/// header column).
std::vector<NgsimRow> read_ngsim(const std::filesystem::path& path);

/// Parses NGSIM text (what read_ngsim reads from a file; `name` stands for the file in messages). Besides
/// the checks above: Vehicle_ID, Global_Time and Lane_ID are whole numbers in [0, 1e9], [0, 1e15] ms and
/// [1, 100], positions within ±1e6 ft, lengths, speeds and accelerations within physical bounds, so that no
/// later conversion or sum overflows.
std::vector<NgsimRow> parse_ngsim(const std::string& text, const std::string& name);

struct NgsimImportSummary {
  std::int64_t rows = 0;
  std::int64_t vehicles = 0;        ///< continuous tracks after splitting at gaps
  std::int64_t lane_changes = 0;    ///< detected (debounced)
  std::int64_t episodes = 0;        ///< written
  std::int64_t skipped_no_ego = 0;  ///< lane changes without a neighbour in the destination lane
  std::int64_t skipped_short = 0;   ///< lane changes whose common window with the ego is too short
  std::int64_t neighbour_rows = 0;  ///< BG rows written (all episodes, all parts)
  int lane_count = 0;
  double lane_width_m = 0.0;
  // --mode all:
  std::int64_t steps_without_neighbour = 0;               ///< 0.1 s steps of a target with no vehicle within range
  std::int64_t skipped_brief = 0;                         ///< runs of one neighbour shorter than min_segment_s
  std::map<std::string, std::int64_t> steps_by_relation;  ///< 0.1 s steps written, per partner relation
  // --split:
  std::map<std::string, std::int64_t> episodes_per_part;  ///< train, validation, test
  std::map<std::string, std::int64_t> vehicles_per_part;
};

/// Parses "TRAIN,VALIDATION,TEST" fractions (each >= 0, summing to 1, TRAIN and TEST > 0). Throws InputError
/// naming --split and the value.
std::vector<double> parse_split(const std::string& text);

/// One run directory of an import, built in memory.
struct NgsimRun {
  std::string part;  ///< "" (OUT itself), or "train", "validation", "test" (OUT/<part>) with a split
  std::vector<std::pair<std::string, std::string>> episode_logs;  ///< episode name, CSV text
  Manifest manifest;
};

/// What import_ngsim writes, built in memory.
struct NgsimConversion {
  NgsimImportSummary summary;
  std::string road_json;       ///< the same road in every run directory
  std::vector<NgsimRun> runs;  ///< one run, or the three parts of options.split
  std::string split_json;      ///< OUT/split.json with options.split, else empty
};

/// The conversion of parsed rows (the part of import_ngsim that touches no file; the fuzzer runs it):
/// tracks on the 100 ms grid, then the episodes of options.mode (one per lane change with its destination-lane
/// neighbour, or every vehicle with its most relevant neighbour), optionally split by vehicle. `source` names
/// the input in messages; `source_file_name` and `source_hash` go into the manifests. Throws InputError for
/// rows from several locations, lane centres that give no road, or bad options (an unknown mode, a split
/// without three fractions, a neighbour range that is not a finite number >= 0).
NgsimConversion convert_ngsim(const std::vector<NgsimRow>& rows, const std::string& source,
                              const std::string& source_file_name, const std::string& source_hash,
                              const NgsimImportOptions& options = {});

/// Reads `input` and writes OUT/episodes/<name>.csv, OUT/road.json and OUT/manifest.json (each atomically,
/// after the whole conversion succeeded; the manifest last); with options.split, one such run directory per
/// part (OUT/train, OUT/validation, OUT/test) and OUT/split.json (seed, fractions, the vehicle ids of each
/// part). Throws InputError for a bad file or options.
NgsimImportSummary import_ngsim(const std::filesystem::path& input, const std::filesystem::path& out,
                                const NgsimImportOptions& options = {});

}  // namespace iaplan::data
