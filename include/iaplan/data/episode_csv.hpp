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

}  // namespace iaplan::data
