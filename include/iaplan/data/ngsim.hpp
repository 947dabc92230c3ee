#pragma once
// `iaplan import-ngsim`: NGSIM vehicle-trajectory files (US-101 / I-80 / Lankershim / Peachtree layout) →
// episode logs in the project's CSV format, one episode per lane change (the lane-changing vehicle is the
// target HDV, its closest neighbour in the destination lane the "ego" with role AV). docs/ngsim_import.md
// lists what is approximated.

#include "iaplan/data/run_output.hpp"

#include <cstdint>
#include <filesystem>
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
  int lane_count = 0;
  double lane_width_m = 0.0;
};

/// What import_ngsim writes, built in memory.
struct NgsimConversion {
  NgsimImportSummary summary;
  std::vector<std::pair<std::string, std::string>> episode_logs;  ///< episode name, CSV text
  std::string road_json;
  Manifest manifest;
};

/// The conversion of parsed rows (the part of import_ngsim that touches no file; the fuzzer runs it):
/// tracks on the 100 ms grid, lane changes, one episode per lane change with its destination-lane
/// neighbour. `source` names the input in messages; `source_file_name` and `source_hash` go into the
/// manifest. Throws InputError for rows from several locations.
NgsimConversion convert_ngsim(const std::vector<NgsimRow>& rows, const std::string& source,
                              const std::string& source_file_name, const std::string& source_hash,
                              const NgsimImportOptions& options = {});

/// Reads `input` and writes OUT/episodes/<name>.csv, OUT/road.json and OUT/manifest.json (each atomically,
/// after the whole conversion succeeded; the manifest last).
NgsimImportSummary import_ngsim(const std::filesystem::path& input, const std::filesystem::path& out,
                                const NgsimImportOptions& options = {});

}  // namespace iaplan::data
