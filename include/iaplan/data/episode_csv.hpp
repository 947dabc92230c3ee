#pragma once
// Episode logs on disk (DESIGN.md §10): OUT/episodes/<episode>.csv, one row per vehicle per step.

#include "iaplan/common/episode_log.hpp"

#include <filesystem>
#include <string>
#include <vector>

namespace iaplan::data {

/// The CSV header line (without newline). Columns carry their units.
const std::string& episode_csv_header();

/// The CSV text of an episode: header plus one line per record, fixed number formatting, so the same
/// records always give the same bytes.
std::string episode_csv(const std::vector<VehicleRecord>& rows);

/// Reads an episode CSV. Throws InputError naming the file, line and column on malformed content.
std::vector<VehicleRecord> read_episode_csv(const std::filesystem::path& path);

/// Parses episode CSV text (what read_episode_csv reads from a file; `name` stands for the file in messages).
/// Columns are found by name, in any order: the 13 vehicle columns (time_s … width_m) are required, the AV's
/// planner and controller columns optional (imported logs have none), and earlier versions' columns that are
/// no longer written (solve_time_s) accepted and ignored; any other name is an error. Every line has the
/// header's number of cells; numbers are finite, time_s in [0, 1e6] s, the integer columns integers in
/// [-1, 1e6]. Throws InputError "NAME:LINE: column 'x_m': 'nan' is not a finite number" and the like on the
/// first malformed cell.
std::vector<VehicleRecord> parse_episode_csv(const std::string& text, const std::string& name);

}  // namespace iaplan::data
