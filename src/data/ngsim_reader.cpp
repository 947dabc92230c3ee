// The NGSIM trajectory reader (include/iaplan/data/ngsim.hpp): the whitespace form of the original files and
// the CSV form with a header, every field checked and every error naming the file, line and column.
#include "iaplan/data/ngsim.hpp"

#include "iaplan/common/error.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

namespace iaplan::data {

namespace fs = std::filesystem;

namespace {

constexpr double kFoot_m = 0.3048;
// Bounds of the integer columns (checked as doubles before any conversion) and of positions. NGSIM's
// Global_Time is Unix time in ms (about 1.1e12 in 2005); lane ids run 1-8.
constexpr double kMaxVehicleId = 1e9;
constexpr double kMaxGlobalTime_ms = 1e15;
constexpr double kMaxLaneId = 100;
constexpr double kMaxDistance_ft = 1e6;

const std::vector<std::string>& standard_columns() {
  static const std::vector<std::string> names = {
      "Vehicle_ID", "Frame_ID", "Total_Frames", "Global_Time", "Local_X",       "Local_Y",
      "Global_X",   "Global_Y", "v_length",     "v_Width",     "v_Class",       "v_Vel",
      "v_Acc",      "Lane_ID",  "Preceding",    "Following",   "Space_Headway", "Time_Headway"};
  return names;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

std::vector<std::string> split_fields(const std::string& line, bool csv) {
  std::vector<std::string> out;
  if (csv) {
    std::stringstream in(line);
    std::string field;
    while (std::getline(in, field, ',')) out.push_back(trim(field));
    if (!line.empty() && line.back() == ',') out.push_back("");
  } else {
    std::istringstream in(line);
    std::string field;
    while (in >> field) out.push_back(field);
  }
  return out;
}

double parse_number(const std::string& text, const std::string& where, const std::string& column) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v)) {
    throw InputError(where + ": column '" + column + "': value '" + text + "' is not a number");
  }
  return v;
}

}  // namespace

std::vector<NgsimRow> read_ngsim(const fs::path& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw InputError("cannot read NGSIM file '" + path.string() + "'");
  std::ostringstream text;
  text << file.rdbuf();
  return parse_ngsim(text.str(), path.string());
}

std::vector<NgsimRow> parse_ngsim(const std::string& text, const std::string& name) {
  std::istringstream in(text);
  std::vector<NgsimRow> rows;
  std::string line;
  int line_no = 0;
  bool csv = false, format_known = false;
  std::map<std::string, std::size_t> column;  // CSV: name → index
  std::size_t csv_columns = 0;
  for (const auto& c : standard_columns()) column[c] = column.size();
  while (std::getline(in, line)) {
    ++line_no;
    const std::string where = name + ":" + std::to_string(line_no);
    if (trim(line).empty()) continue;
    if (!format_known) {
      format_known = true;
      if (lower(line).find("vehicle_id") != std::string::npos) {
        csv = true;
        const auto header = split_fields(line, true);
        column.clear();
        for (std::size_t i = 0; i < header.size(); ++i) column[lower(header[i])] = i;
        for (const auto& c : standard_columns()) {
          if (!column.count(lower(c))) throw InputError(where + ": header lacks the NGSIM column '" + c + "'");
        }
        csv_columns = header.size();
        std::map<std::string, std::size_t> named;
        for (const auto& c : standard_columns()) named[c] = column[lower(c)];
        if (column.count("location")) named["Location"] = column["location"];
        column = named;
        continue;
      }
      if (line.find(',') != std::string::npos) {
        throw InputError(where + ": comma-separated NGSIM data needs the header line (Vehicle_ID,Frame_ID,...)");
      }
    }
    const auto fields = split_fields(line, csv);
    if (csv ? fields.size() != csv_columns : fields.size() < standard_columns().size()) {
      throw InputError(where + ": expected " + std::to_string(csv ? csv_columns : standard_columns().size()) +
                       " columns, found " + std::to_string(fields.size()));
    }
    const auto get = [&](const char* c) { return parse_number(fields[column.at(c)], where, c); };
    // A whole number in [lo, hi], checked before any conversion to an integer type.
    const auto whole = [&](const char* c, double lo, double hi, const char* expected) {
      const double v = get(c);
      if (v < lo || v > hi || v != std::floor(v)) {
        throw InputError(where + ": column '" + c + "': value '" + fields[column.at(c)] + "' is not " + expected);
      }
      return v;
    };
    // Lengths and kinematics in feet (ft/s, ft/s^2): bounded so that no later sum or product overflows.
    const auto bounded = [&](const char* c, double lo, double hi, const char* expected) {
      const double v = get(c);
      if (v < lo || v > hi) {
        throw InputError(where + ": column '" + c + "': value '" + fields[column.at(c)] + "' is not " + expected);
      }
      return v;
    };
    NgsimRow row;
    row.line = line_no;
    row.vehicle_id = static_cast<std::int64_t>(whole("Vehicle_ID", 0, kMaxVehicleId, "a vehicle id in [0, 1e9]"));
    row.global_time_ms =
        static_cast<std::int64_t>(std::llround(bounded("Global_Time", 0, kMaxGlobalTime_ms, "a time in [0, 1e15] ms")));
    row.local_x_m =
        bounded("Local_X", -kMaxDistance_ft, kMaxDistance_ft, "a lateral position in [-1e6, 1e6] ft") * kFoot_m;
    row.local_y_m =
        bounded("Local_Y", -kMaxDistance_ft, kMaxDistance_ft, "a longitudinal position in [-1e6, 1e6] ft") * kFoot_m;
    row.length_m = bounded("v_length", 0.0, 1000.0, "a vehicle length in [0, 1000] ft") * kFoot_m;
    row.width_m = bounded("v_Width", 0.0, 100.0, "a vehicle width in [0, 100] ft") * kFoot_m;
    row.speed_mps = bounded("v_Vel", -1000.0, 1000.0, "a speed in [-1000, 1000] ft/s") * kFoot_m;
    row.acceleration_mps2 = bounded("v_Acc", -1000.0, 1000.0, "an acceleration in [-1000, 1000] ft/s^2") * kFoot_m;
    row.lane_id = static_cast<int>(whole("Lane_ID", 1, kMaxLaneId, "a lane number in [1, 100]"));
    if (column.count("Location")) row.location = fields[column.at("Location")];
    rows.push_back(row);
  }
  if (rows.empty()) throw InputError("NGSIM file '" + name + "' has no data rows");
  return rows;
}

}  // namespace iaplan::data
