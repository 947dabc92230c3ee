#include "iaplan/data/episode_csv.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"

#include <cerrno>
#include <cmath>
#include <limits>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace iaplan::data {

const std::string& episode_csv_header() {
  static const std::string header =
      "time_s,vehicle_id,role,x_m,y_m,vx_mps,vy_mps,ax_mps2,heading_rad,yaw_rate_radps,lane_index,length_m,"
      "width_m,selected_candidate,feasible_candidates,mpc_status,solve_time_s,candidates,closeness,rejected_side_slip,"
      "rejected_safety_distance,rejected_no_prediction,planner_status,tracking_error_m,prediction_fallbacks";
  return header;
}

namespace {

// A number with fixed precision, or an empty cell for NaN (not applicable).
std::string optional_number(double v, const char* format) {
  if (std::isnan(v)) {
    return "";
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

}  // namespace

std::string episode_csv(const std::vector<VehicleRecord>& rows) {
  std::string out = episode_csv_header() + "\n";
  out.reserve(out.size() + rows.size() * 140);
  char line[768];
  for (const auto& r : rows) {
    std::snprintf(line, sizeof line,
                  "%.2f,%s,%s,%.4f,%.4f,%.4f,%.4f,%.4f,%.6f,%.6f,%d,%.2f,%.2f,%d,%d,%s,%.6f,%d,%s,%d,%d,%d,%s,%s,%d\n",
                  r.time_s, r.vehicle_id.c_str(), to_string(r.role), r.x_m, r.y_m, r.vx_mps, r.vy_mps, r.ax_mps2,
                  r.heading_rad, r.yaw_rate_radps, r.lane_index, r.length_m, r.width_m, r.selected_candidate,
                  r.feasible_candidates, r.mpc_status.c_str(), r.solve_time_s, r.candidates,
                  optional_number(r.closeness, "%.6f").c_str(), r.rejected_side_slip, r.rejected_safety_distance,
                  r.rejected_no_prediction, r.planner_status.c_str(),
                  optional_number(r.tracking_error_m, "%.4f").c_str(), r.prediction_fallbacks);
    out += line;
  }
  return out;
}

namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) {
    out.push_back(cell);
  }
  if (!line.empty() && line.back() == ',') {
    out.emplace_back();
  }
  return out;
}

}  // namespace

std::vector<VehicleRecord> read_episode_csv(const std::filesystem::path& path) {
  const std::string text = read_file(path);
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line)) {
    throw InputError(path.string() + ": empty file (expected an episode CSV with header '" + episode_csv_header() +
                     "')");
  }
  if (!line.empty() && line.back() == '\r') {
    line.pop_back();
  }
  const auto header = split(line);
  const auto expected = split(episode_csv_header());
  // The first 13 columns are required; the AV planner columns are optional (imported logs lack them).
  for (std::size_t i = 0; i < 13; ++i) {
    if (i >= header.size() || header[i] != expected[i]) {
      throw InputError(path.string() + ":1: column " + std::to_string(i + 1) + " should be '" + expected[i] +
                       "', found '" + (i < header.size() ? header[i] : std::string("<missing>")) + "'");
    }
  }
  std::vector<VehicleRecord> rows;
  std::size_t line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') {
      line.pop_back();
    }
    if (line.empty()) {
      continue;
    }
    const auto cells = split(line);
    auto where = [&](std::size_t col) {
      return path.string() + ":" + std::to_string(line_no) + ": column '" +
             (col < expected.size() ? expected[col] : std::string("?")) + "'";
    };
    if (cells.size() < 13) {
      throw InputError(path.string() + ":" + std::to_string(line_no) + ": expected at least 13 columns, found " +
                       std::to_string(cells.size()));
    }
    auto number = [&](std::size_t col) {
      const char* begin = cells[col].c_str();
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(begin, &end);
      if (end == begin || *end != '\0' || errno == ERANGE) {
        throw InputError(where(col) + ": '" + cells[col] + "' is not a number");
      }
      return v;
    };
    VehicleRecord r;
    r.time_s = number(0);
    r.vehicle_id = cells[1];
    if (!role_from_string(cells[2], r.role)) {
      throw InputError(where(2) + ": '" + cells[2] + "' is not one of AV, HDV, BG");
    }
    r.x_m = number(3);
    r.y_m = number(4);
    r.vx_mps = number(5);
    r.vy_mps = number(6);
    r.ax_mps2 = number(7);
    r.heading_rad = number(8);
    r.yaw_rate_radps = number(9);
    r.lane_index = static_cast<int>(number(10));
    r.length_m = number(11);
    r.width_m = number(12);
    // Empty optional cells stand for "not applicable" (NaN).
    auto optional = [&](std::size_t col) {
      return cells[col].empty() ? std::numeric_limits<double>::quiet_NaN() : number(col);
    };
    if (cells.size() >= 17) {
      r.selected_candidate = static_cast<int>(number(13));
      r.feasible_candidates = static_cast<int>(number(14));
      r.mpc_status = cells[15];
      r.solve_time_s = number(16);
    }
    if (cells.size() >= 25) {
      r.candidates = static_cast<int>(number(17));
      r.closeness = optional(18);
      r.rejected_side_slip = static_cast<int>(number(19));
      r.rejected_safety_distance = static_cast<int>(number(20));
      r.rejected_no_prediction = static_cast<int>(number(21));
      r.planner_status = cells[22];
      r.tracking_error_m = optional(23);
      r.prediction_fallbacks = static_cast<int>(number(24));
    }
    rows.push_back(std::move(r));
  }
  return rows;
}

}  // namespace iaplan::data
