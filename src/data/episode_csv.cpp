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
#include <map>
#include <set>
#include <sstream>

namespace iaplan::data {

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

std::string fixed(double v, const char* format) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

constexpr double kMaxTime_s = 1e6;  // far beyond any episode; keeps step indices far from overflow
constexpr long kMinInteger = -1;    // -1: "none" (off any lane, no candidate)
constexpr long kMaxInteger = 1000000;

/// The cells of one data line, addressed by column name, with messages that name the file, the line and the
/// column.
class Row {
 public:
  Row(const std::string& name, std::size_t line_no, const std::map<std::string, std::size_t>& index,
      std::vector<std::string> cells)
      : name_(name), line_no_(line_no), index_(index), cells_(std::move(cells)) {}

  bool has(const char* column) const { return index_.count(column) != 0; }
  std::string where(const char* column) const {
    return name_ + ":" + std::to_string(line_no_) + ": column '" + column + "'";
  }
  const std::string& text(const char* column) const { return cells_[index_.at(column)]; }

  double number(const char* column) const {
    const std::string& cell = text(column);
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(cell.c_str(), &end);
    if (cell.empty() || end != cell.c_str() + cell.size() || errno == ERANGE) {
      throw InputError(where(column) + ": '" + cell + "' is not a number");
    }
    if (!std::isfinite(v)) {
      throw InputError(where(column) + ": '" + cell + "' is not a finite number");
    }
    return v;
  }

  /// Empty cells stand for "not applicable" (NaN).
  double optional_number(const char* column) const {
    return text(column).empty() ? std::numeric_limits<double>::quiet_NaN() : number(column);
  }

  int integer(const char* column) const {
    const std::string& cell = text(column);
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(cell.c_str(), &end, 10);
    if (cell.empty() || end != cell.c_str() + cell.size() || errno == ERANGE || v < kMinInteger || v > kMaxInteger) {
      throw InputError(where(column) + ": '" + cell + "' is not an integer in [" + std::to_string(kMinInteger) + ", " +
                       std::to_string(kMaxInteger) + "]");
    }
    return static_cast<int>(v);
  }

 private:
  const std::string& name_;
  std::size_t line_no_;
  const std::map<std::string, std::size_t>& index_;
  std::vector<std::string> cells_;
};

/// One column of the episode CSV: its name, whether every file has it, how a record's value is written and
/// read. Columns are addressed by name: the writer, the reader and the tests use this one table.
struct Column {
  const char* name;
  bool required;
  std::string (*write)(const VehicleRecord&);
  void (*read)(const Row&, VehicleRecord&);
};

const std::vector<Column>& columns() {
  using R = VehicleRecord;
  static const std::vector<Column> table = {
      {"time_s", true, [](const R& r) { return fixed(r.time_s, "%.2f"); },
       [](const Row& row, R& r) {
         r.time_s = row.number("time_s");
         if (r.time_s < 0.0 || r.time_s > kMaxTime_s) {
           throw InputError(row.where("time_s") + ": '" + row.text("time_s") + "' is not a time in [0, 1e6] s");
         }
       }},
      {"vehicle_id", true, [](const R& r) { return r.vehicle_id; },
       [](const Row& row, R& r) {
         r.vehicle_id = row.text("vehicle_id");
         if (r.vehicle_id.empty()) {
           throw InputError(row.where("vehicle_id") + ": empty vehicle id");
         }
       }},
      {"role", true, [](const R& r) { return std::string(to_string(r.role)); },
       [](const Row& row, R& r) {
         if (!role_from_string(row.text("role"), r.role)) {
           throw InputError(row.where("role") + ": '" + row.text("role") + "' is not one of AV, HDV, BG");
         }
       }},
      {"x_m", true, [](const R& r) { return fixed(r.x_m, "%.4f"); },
       [](const Row& row, R& r) { r.x_m = row.number("x_m"); }},
      {"y_m", true, [](const R& r) { return fixed(r.y_m, "%.4f"); },
       [](const Row& row, R& r) { r.y_m = row.number("y_m"); }},
      {"vx_mps", true, [](const R& r) { return fixed(r.vx_mps, "%.4f"); },
       [](const Row& row, R& r) { r.vx_mps = row.number("vx_mps"); }},
      {"vy_mps", true, [](const R& r) { return fixed(r.vy_mps, "%.4f"); },
       [](const Row& row, R& r) { r.vy_mps = row.number("vy_mps"); }},
      {"ax_mps2", true, [](const R& r) { return fixed(r.ax_mps2, "%.4f"); },
       [](const Row& row, R& r) { r.ax_mps2 = row.number("ax_mps2"); }},
      {"heading_rad", true, [](const R& r) { return fixed(r.heading_rad, "%.6f"); },
       [](const Row& row, R& r) { r.heading_rad = row.number("heading_rad"); }},
      {"yaw_rate_radps", true, [](const R& r) { return fixed(r.yaw_rate_radps, "%.6f"); },
       [](const Row& row, R& r) { r.yaw_rate_radps = row.number("yaw_rate_radps"); }},
      {"lane_index", true, [](const R& r) { return std::to_string(r.lane_index); },
       [](const Row& row, R& r) { r.lane_index = row.integer("lane_index"); }},
      {"length_m", true, [](const R& r) { return fixed(r.length_m, "%.2f"); },
       [](const Row& row, R& r) { r.length_m = row.number("length_m"); }},
      {"width_m", true, [](const R& r) { return fixed(r.width_m, "%.2f"); },
       [](const Row& row, R& r) { r.width_m = row.number("width_m"); }},
      // The AV's planner and controller state (DESIGN.md §10): optional, absent from imported logs.
      {"selected_candidate", false, [](const R& r) { return std::to_string(r.selected_candidate); },
       [](const Row& row, R& r) { r.selected_candidate = row.integer("selected_candidate"); }},
      {"feasible_candidates", false, [](const R& r) { return std::to_string(r.feasible_candidates); },
       [](const Row& row, R& r) { r.feasible_candidates = row.integer("feasible_candidates"); }},
      {"mpc_status", false, [](const R& r) { return r.mpc_status; },
       [](const Row& row, R& r) { r.mpc_status = row.text("mpc_status"); }},
      {"mpc_iterations", false, [](const R& r) { return std::to_string(r.mpc_iterations); },
       [](const Row& row, R& r) { r.mpc_iterations = row.integer("mpc_iterations"); }},
      {"candidates", false, [](const R& r) { return std::to_string(r.candidates); },
       [](const Row& row, R& r) { r.candidates = row.integer("candidates"); }},
      {"closeness", false, [](const R& r) { return optional_number(r.closeness, "%.6f"); },
       [](const Row& row, R& r) { r.closeness = row.optional_number("closeness"); }},
      {"rejected_side_slip", false, [](const R& r) { return std::to_string(r.rejected_side_slip); },
       [](const Row& row, R& r) { r.rejected_side_slip = row.integer("rejected_side_slip"); }},
      {"rejected_off_road", false, [](const R& r) { return std::to_string(r.rejected_off_road); },
       [](const Row& row, R& r) { r.rejected_off_road = row.integer("rejected_off_road"); }},
      {"rejected_safety_distance", false, [](const R& r) { return std::to_string(r.rejected_safety_distance); },
       [](const Row& row, R& r) { r.rejected_safety_distance = row.integer("rejected_safety_distance"); }},
      {"rejected_no_prediction", false, [](const R& r) { return std::to_string(r.rejected_no_prediction); },
       [](const Row& row, R& r) { r.rejected_no_prediction = row.integer("rejected_no_prediction"); }},
      {"planner_status", false, [](const R& r) { return r.planner_status; },
       [](const Row& row, R& r) { r.planner_status = row.text("planner_status"); }},
      {"tracking_error_m", false, [](const R& r) { return optional_number(r.tracking_error_m, "%.4f"); },
       [](const Row& row, R& r) { r.tracking_error_m = row.optional_number("tracking_error_m"); }},
      {"prediction_fallbacks", false, [](const R& r) { return std::to_string(r.prediction_fallbacks); },
       [](const Row& row, R& r) { r.prediction_fallbacks = row.integer("prediction_fallbacks"); }},
  };
  return table;
}

// Columns of logs written by earlier versions that are accepted and not read (the MPC's wall-clock solve time
// moved to timing/: DESIGN.md §14).
const std::set<std::string>& legacy_columns() {
  static const std::set<std::string> legacy = {"solve_time_s"};
  return legacy;
}

}  // namespace

const std::string& episode_csv_header() {
  static const std::string header = [] {
    std::string h;
    for (const Column& c : columns()) {
      h += (h.empty() ? "" : ",") + std::string(c.name);
    }
    return h;
  }();
  return header;
}

std::string episode_csv(const std::vector<VehicleRecord>& rows) {
  std::string out = episode_csv_header() + "\n";
  out.reserve(out.size() + rows.size() * 140);
  for (const auto& r : rows) {
    bool first = true;
    for (const Column& c : columns()) {
      if (!first) out += ',';
      out += c.write(r);
      first = false;
    }
    out += '\n';
  }
  return out;
}

std::vector<VehicleRecord> read_episode_csv(const std::filesystem::path& path) {
  return parse_episode_csv(read_file(path), path.string());
}

namespace {

// The header's column names and their positions; every name known, none twice, the required ones present.
std::map<std::string, std::size_t> header_index(const std::vector<std::string>& header, const std::string& name) {
  std::map<std::string, std::size_t> index;
  std::set<std::string> known = legacy_columns();
  for (const Column& c : columns()) known.insert(c.name);
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (known.count(header[i]) == 0) {
      throw InputError(name + ":1: column " + std::to_string(i + 1) + " '" + header[i] +
                       "' is not an episode-log column (expected the columns of '" + episode_csv_header() + "')");
    }
    if (!index.emplace(header[i], i).second) {
      throw InputError(name + ":1: column '" + header[i] + "' appears twice");
    }
  }
  for (const Column& c : columns()) {
    if (c.required && index.count(c.name) == 0) {
      throw InputError(name + ":1: missing column '" + std::string(c.name) + "' (expected the columns of '" +
                       episode_csv_header() + "')");
    }
  }
  return index;
}

}  // namespace

std::vector<VehicleRecord> parse_episode_csv(const std::string& text, const std::string& name) {
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line)) {
    throw InputError(name + ": empty file (expected an episode CSV with header '" + episode_csv_header() + "')");
  }
  if (!line.empty() && line.back() == '\r') {
    line.pop_back();
  }
  const std::vector<std::string> header = split_csv_line(line);
  const std::map<std::string, std::size_t> index = header_index(header, name);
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
    auto cells = split_csv_line(line);
    if (cells.size() != header.size()) {
      throw InputError(name + ":" + std::to_string(line_no) + ": expected " + std::to_string(header.size()) +
                       " columns as in the header, found " + std::to_string(cells.size()) +
                       (cells.size() < header.size() ? " (truncated line?)" : ""));
    }
    const Row row(name, line_no, index, std::move(cells));
    VehicleRecord r;
    for (const Column& c : columns()) {
      if (row.has(c.name)) {
        c.read(row, r);
      }
    }
    rows.push_back(std::move(r));
  }
  return rows;
}

}  // namespace iaplan::data
