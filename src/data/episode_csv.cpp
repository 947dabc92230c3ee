#include "iaplan/data/episode_csv.hpp"
#include "data/csv_cells.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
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

constexpr std::size_t kRequiredColumns = 13;  // vehicle columns; the planner columns are optional (older imports)
constexpr std::size_t kPlannerColumns = 17;   // planner columns without the closed-loop columns 18–25
constexpr double kMaxTime_s = 1e6;            // far beyond any episode; keeps step indices far from overflow
constexpr long kMinInteger = -1;              // -1: "none" (off any lane, no candidate)
constexpr long kMaxInteger = 1000000;

std::vector<std::string> split(const std::string& line) { return split_csv_line(line); }

/// The cells of one data line, with messages that name the file, the line and the column.
class Row {
 public:
  Row(const std::string& name, std::size_t line_no, const std::vector<std::string>& columns,
      std::vector<std::string> cells)
      : name_(name), line_no_(line_no), columns_(columns), cells_(std::move(cells)) {}

  std::string where(std::size_t col) const {
    return name_ + ":" + std::to_string(line_no_) + ": column '" + columns_[col] + "'";
  }
  const std::string& text(std::size_t col) const { return cells_[col]; }

  double number(std::size_t col) const {
    const std::string& cell = cells_[col];
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(cell.c_str(), &end);
    if (cell.empty() || end != cell.c_str() + cell.size() || errno == ERANGE) {
      throw InputError(where(col) + ": '" + cell + "' is not a number");
    }
    if (!std::isfinite(v)) {
      throw InputError(where(col) + ": '" + cell + "' is not a finite number");
    }
    return v;
  }

  int integer(std::size_t col) const {
    const std::string& cell = cells_[col];
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(cell.c_str(), &end, 10);
    if (cell.empty() || end != cell.c_str() + cell.size() || errno == ERANGE || v < kMinInteger || v > kMaxInteger) {
      throw InputError(where(col) + ": '" + cell + "' is not an integer in [" + std::to_string(kMinInteger) + ", " +
                       std::to_string(kMaxInteger) + "]");
    }
    return static_cast<int>(v);
  }

 private:
  const std::string& name_;
  std::size_t line_no_;
  const std::vector<std::string>& columns_;
  std::vector<std::string> cells_;
};

}  // namespace

std::vector<VehicleRecord> read_episode_csv(const std::filesystem::path& path) {
  return parse_episode_csv(read_file(path), path.string());
}

std::vector<VehicleRecord> parse_episode_csv(const std::string& text, const std::string& name) {
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line)) {
    throw InputError(name + ": empty file (expected an episode CSV with header '" + episode_csv_header() + "')");
  }
  if (!line.empty() && line.back() == '\r') {
    line.pop_back();
  }
  const auto header = split(line);
  const auto expected = split(episode_csv_header());
  for (std::size_t i = 0; i < std::max(kRequiredColumns, std::min(header.size(), expected.size())); ++i) {
    if (i >= header.size() || header[i] != expected[i]) {
      throw InputError(name + ":1: column " + std::to_string(i + 1) + " should be '" + expected[i] + "', found '" +
                       (i < header.size() ? header[i] : std::string("<missing>")) + "'");
    }
  }
  if (header.size() != kRequiredColumns && header.size() != kPlannerColumns && header.size() != expected.size()) {
    throw InputError(name + ":1: expected " + std::to_string(kRequiredColumns) + ", " +
                     std::to_string(kPlannerColumns) + " or " + std::to_string(expected.size()) +
                     " columns in the header, found " + std::to_string(header.size()));
  }
  const bool planner_columns = header.size() >= kPlannerColumns;
  const bool closed_loop_columns = header.size() == expected.size();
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
    auto cells = split(line);
    if (cells.size() != header.size()) {
      throw InputError(name + ":" + std::to_string(line_no) + ": expected " + std::to_string(header.size()) +
                       " columns as in the header, found " + std::to_string(cells.size()) +
                       (cells.size() < header.size() ? " (truncated line?)" : ""));
    }
    const Row row(name, line_no, expected, std::move(cells));
    VehicleRecord r;
    r.time_s = row.number(0);
    if (r.time_s < 0.0 || r.time_s > kMaxTime_s) {
      throw InputError(row.where(0) + ": '" + row.text(0) + "' is not a time in [0, 1e6] s");
    }
    r.vehicle_id = row.text(1);
    if (r.vehicle_id.empty()) {
      throw InputError(row.where(1) + ": empty vehicle id");
    }
    if (!role_from_string(row.text(2), r.role)) {
      throw InputError(row.where(2) + ": '" + row.text(2) + "' is not one of AV, HDV, BG");
    }
    r.x_m = row.number(3);
    r.y_m = row.number(4);
    r.vx_mps = row.number(5);
    r.vy_mps = row.number(6);
    r.ax_mps2 = row.number(7);
    r.heading_rad = row.number(8);
    r.yaw_rate_radps = row.number(9);
    r.lane_index = row.integer(10);
    r.length_m = row.number(11);
    r.width_m = row.number(12);
    if (planner_columns) {
      r.selected_candidate = row.integer(13);
      r.feasible_candidates = row.integer(14);
      r.mpc_status = row.text(15);
      r.solve_time_s = row.number(16);
    }
    if (closed_loop_columns) {
      // Empty optional cells stand for "not applicable" (NaN).
      auto optional = [&](std::size_t col) {
        return row.text(col).empty() ? std::numeric_limits<double>::quiet_NaN() : row.number(col);
      };
      r.candidates = row.integer(17);
      r.closeness = optional(18);
      r.rejected_side_slip = row.integer(19);
      r.rejected_safety_distance = row.integer(20);
      r.rejected_no_prediction = row.integer(21);
      r.planner_status = row.text(22);
      r.tracking_error_m = optional(23);
      r.prediction_fallbacks = row.integer(24);
    }
    rows.push_back(std::move(r));
  }
  return rows;
}

}  // namespace iaplan::data
