#include "iaplan/data/ngsim.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/common/road.hpp"
#include "iaplan/data/episode_csv.hpp"
#include "iaplan/data/run_output.hpp"
#include <tuple>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace iaplan::data {

namespace fs = std::filesystem;

namespace {

constexpr double kFoot_m = 0.3048;
constexpr std::int64_t kStep_ms = 100;  // NGSIM is 10 Hz
// Bounds of the integer columns (checked as doubles before any conversion) and of positions. NGSIM's
// Global_Time is Unix time in ms (about 1.1e12 in 2005); lane ids run 1-8.
constexpr double kMaxVehicleId = 1e9;
constexpr double kMaxGlobalTime_ms = 1e15;
constexpr double kMaxLaneId = 100;
constexpr double kMaxDistance_ft = 1e6;
constexpr double kMinLaneWidth_m = 1.0;
constexpr double kMaxLaneWidth_m = 20.0;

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

struct Sample {
  std::int64_t t_ms = 0;
  double s_m = 0.0;        // longitudinal (Local_Y)
  double local_x_m = 0.0;  // lateral from the left edge
  double speed_mps = 0.0;
  double acceleration_mps2 = 0.0;
  int lane_id = 0;
  double length_m = 0.0;
  double width_m = 0.0;
  // Derived.
  double d_m = 0.0, vs_mps = 0.0, vd_mps = 0.0, heading_rad = 0.0, yaw_rate_radps = 0.0;
  int lane_index = 0;
};

struct Track {
  std::int64_t vehicle_id = 0;
  std::vector<Sample> samples;  // every 100 ms, no gaps
  std::int64_t t0() const { return samples.front().t_ms; }
  std::int64_t t1() const { return samples.back().t_ms; }
  const Sample* at(std::int64_t t_ms) const {
    if (t_ms < t0() || t_ms > t1()) return nullptr;
    return &samples[static_cast<std::size_t>((t_ms - t0()) / kStep_ms)];
  }
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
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

NgsimImportSummary import_ngsim(const fs::path& input, const fs::path& out, const NgsimImportOptions& o) {
  std::ifstream file(input, std::ios::binary);
  if (!file) throw InputError("cannot read NGSIM file '" + input.string() + "'");
  std::ostringstream text;
  text << file.rdbuf();
  const NgsimConversion c = convert_ngsim(parse_ngsim(text.str(), input.string()), input.string(),
                                          input.filename().string(), fnv1a_hex(text.str()), o);
  // Everything is computed before anything is written; the manifest goes last (a directory with a manifest
  // is complete).
  for (const auto& [name, csv] : c.episode_logs) write_file_atomic(episode_csv_path(out, name), csv);
  write_file_atomic(out / "road.json", c.road_json);
  fs::create_directories(out / "episodes");
  write_file_atomic(out / "manifest.json", c.manifest.to_json());
  return c.summary;
}

NgsimConversion convert_ngsim(const std::vector<NgsimRow>& rows, const std::string& source,
                              const std::string& source_file_name, const std::string& source_hash,
                              const NgsimImportOptions& o) {
  NgsimConversion conversion;
  NgsimImportSummary& summary = conversion.summary;
  summary.rows = static_cast<std::int64_t>(rows.size());
  std::set<std::string> locations;
  for (const auto& r : rows) locations.insert(r.location);
  if (locations.size() > 1) {
    std::string list;
    for (const auto& l : locations) list += (list.empty() ? "" : ", ") + l;
    throw InputError(source + ": several locations (" + list +
                     "): import one location at a time (the road geometry is per location)");
  }

  // 1. Road geometry: lane centres as medians of the lateral position per NGSIM lane, ordered right to left.
  std::map<int, std::vector<double>> lateral_by_lane;
  for (const auto& r : rows) lateral_by_lane[r.lane_id].push_back(r.local_x_m);
  std::vector<std::pair<double, int>> centres;  // (local_x centre, lane id), rightmost first
  for (const auto& [lane, xs] : lateral_by_lane) centres.emplace_back(median(xs), lane);
  std::sort(centres.begin(), centres.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<double> spacing;
  for (std::size_t i = 1; i < centres.size(); ++i) spacing.push_back(centres[i - 1].first - centres[i].first);
  const double lane_width_m = spacing.empty() ? 12.0 * kFoot_m : median(spacing);
  // road.json's readers accept lane widths of 0.1-100 m; a real road's lanes are 2.5-5 m wide.
  if (lane_width_m < kMinLaneWidth_m || lane_width_m > kMaxLaneWidth_m) {
    char width[32];
    std::snprintf(width, sizeof width, "%.3g", lane_width_m);
    throw InputError(source + ": the lane centres (median Local_X of each of " + std::to_string(centres.size()) +
                     " Lane_IDs) give a lane width of " + width + " m, expected 1 to 20 m (are Local_X and Lane_ID " +
                     "consistent?)");
  }
  const double right_edge_local_x = centres.front().first + 0.5 * lane_width_m;
  std::map<int, int> lane_index_of;
  for (std::size_t i = 0; i < centres.size(); ++i) lane_index_of[centres[i].second] = static_cast<int>(i);
  summary.lane_count = static_cast<int>(centres.size());
  summary.lane_width_m = lane_width_m;

  // 2. Tracks on a 100 ms grid keyed on Global_Time: short gaps interpolated, long gaps split the track.
  std::map<std::int64_t, std::vector<const NgsimRow*>> by_vehicle;
  for (const auto& r : rows) by_vehicle[r.vehicle_id].push_back(&r);
  std::vector<Track> tracks;
  const std::int64_t max_gap_ms = static_cast<std::int64_t>(std::llround(o.max_interpolated_gap_s * 1000.0));
  double s_min = 1e300, s_max = -1e300;
  for (auto& [id, list] : by_vehicle) {
    std::stable_sort(list.begin(), list.end(),
                     [](const NgsimRow* a, const NgsimRow* b) { return a->global_time_ms < b->global_time_ms; });
    Track track;
    track.vehicle_id = id;
    const auto flush = [&] {
      if (track.samples.size() >= 2) tracks.push_back(track);
      track.samples.clear();
    };
    for (const NgsimRow* r : list) {
      Sample s;
      s.t_ms = (r->global_time_ms + kStep_ms / 2) / kStep_ms * kStep_ms;
      s.s_m = r->local_y_m;
      s.local_x_m = r->local_x_m;
      s.speed_mps = r->speed_mps;
      s.acceleration_mps2 = r->acceleration_mps2;
      s.lane_id = r->lane_id;
      s.length_m = r->length_m;
      s.width_m = r->width_m;
      s_min = std::min(s_min, s.s_m);
      s_max = std::max(s_max, s.s_m);
      if (!track.samples.empty()) {
        const Sample prev = track.samples.back();  // a copy: the interpolation below appends to samples
        const std::int64_t gap = s.t_ms - prev.t_ms;
        if (gap <= 0) continue;  // duplicate instant: keep the first row
        if (gap > max_gap_ms) {
          flush();
        } else {
          for (std::int64_t t = prev.t_ms + kStep_ms; t < s.t_ms; t += kStep_ms) {
            const double w = static_cast<double>(t - prev.t_ms) / static_cast<double>(gap);
            Sample m = track.samples.back();
            m.t_ms = t;
            m.s_m = prev.s_m + w * (s.s_m - prev.s_m);
            m.local_x_m = prev.local_x_m + w * (s.local_x_m - prev.local_x_m);
            m.speed_mps = prev.speed_mps + w * (s.speed_mps - prev.speed_mps);
            m.acceleration_mps2 = prev.acceleration_mps2 + w * (s.acceleration_mps2 - prev.acceleration_mps2);
            track.samples.push_back(m);
          }
        }
      }
      track.samples.push_back(s);
    }
    flush();
  }
  summary.vehicles = static_cast<std::int64_t>(tracks.size());

  // 3. Road frame and derivatives: d from the right edge (positive left); vd from a 0.5 s moving average of
  //    d; vs from the speed magnitude; heading from (vs, vd); yaw rate by central differences.
  for (auto& tr : tracks) {
    auto& ss = tr.samples;
    const int n = static_cast<int>(ss.size());
    std::vector<double> smooth(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      ss[i].d_m = right_edge_local_x - ss[i].local_x_m;
      ss[i].lane_index = lane_index_of.at(ss[i].lane_id);
    }
    for (int i = 0; i < n; ++i) {
      double sum = 0.0;
      int count = 0;
      for (int j = std::max(0, i - 2); j <= std::min(n - 1, i + 2); ++j, ++count) sum += ss[j].d_m;
      smooth[i] = sum / count;
    }
    for (int i = 0; i < n; ++i) {
      const int a = std::max(0, i - 1), b = std::min(n - 1, i + 1);
      ss[i].vd_mps = (smooth[b] - smooth[a]) / ((b - a) * kStep_ms / 1000.0);
      ss[i].vs_mps = std::sqrt(std::max(ss[i].speed_mps * ss[i].speed_mps - ss[i].vd_mps * ss[i].vd_mps, 0.0));
      ss[i].heading_rad = std::atan2(ss[i].vd_mps, std::max(ss[i].vs_mps, 1e-3));
    }
    for (int i = 0; i < n; ++i) {
      const int a = std::max(0, i - 1), b = std::min(n - 1, i + 1);
      ss[i].yaw_rate_radps = (ss[b].heading_rad - ss[a].heading_rad) / ((b - a) * kStep_ms / 1000.0);
    }
  }

  // 4. Time index for neighbour look-ups.
  std::map<std::int64_t, std::vector<int>> present;  // t_ms → track indices
  for (int i = 0; i < static_cast<int>(tracks.size()); ++i) {
    for (const auto& s : tracks[i].samples) present[s.t_ms].push_back(i);
  }

  // 5. Lane changes (lane held settle_s before and after) → episodes with the closest destination-lane
  //    neighbour as the ego.
  const int settle = std::max(1, static_cast<int>(std::lround(o.settle_s * 1000.0 / kStep_ms)));
  Manifest& manifest = conversion.manifest;
  for (int ti = 0; ti < static_cast<int>(tracks.size()); ++ti) {
    const auto& ss = tracks[ti].samples;
    const int n = static_cast<int>(ss.size());
    for (int i = settle; i + settle <= n; ++i) {
      if (ss[i].lane_id == ss[i - 1].lane_id) continue;
      bool stable = true;
      for (int j = i - settle; j < i && stable; ++j) stable = ss[j].lane_id == ss[i - 1].lane_id;
      for (int j = i; j < i + settle && stable; ++j) stable = ss[j].lane_id == ss[i].lane_id;
      if (!stable) continue;
      ++summary.lane_changes;
      const std::int64_t t_c = ss[i].t_ms;
      int ego = -1;
      double best = o.max_ego_distance_m;
      for (int other : present[t_c]) {
        if (other == ti) continue;
        const Sample* s = tracks[other].at(t_c);
        if (s->lane_id != ss[i].lane_id) continue;
        const double gap = std::abs(s->s_m - ss[i].s_m);
        if (gap <= best) {
          best = gap;
          ego = other;
        }
      }
      if (ego < 0) {
        ++summary.skipped_no_ego;
        continue;
      }
      const Track& target = tracks[ti];
      const Track& neighbour = tracks[ego];
      const std::int64_t t_start =
          std::max({t_c - static_cast<std::int64_t>(o.history_s * 1000.0), target.t0(), neighbour.t0()});
      const std::int64_t t_end =
          std::min({t_c + static_cast<std::int64_t>(o.future_s * 1000.0), target.t1(), neighbour.t1()});
      if (static_cast<double>(t_end - t_start) / 1000.0 + 1e-9 < o.min_episode_s) {
        ++summary.skipped_short;
        continue;
      }
      char name[96];
      std::snprintf(name, sizeof(name), "ngsim_v%lld_t%lld", static_cast<long long>(target.vehicle_id),
                    static_cast<long long>(t_c));
      // Episode log in the project's format: the neighbour as the ego (role AV), the lane-changer as the
      // target. x = Local_Y, y = lateral offset from the right road edge; SUMO-like kinematic vehicles
      // (body-frame vy = 0, heading along the velocity).
      std::vector<VehicleRecord> rows;
      for (std::int64_t t = t_start; t <= t_end; t += kStep_ms) {
        for (const auto& [track, id, role] :
             {std::tuple<const Track*, const char*, Role>{&neighbour, kEgoId, Role::kAv},
              {&target, kTargetId, Role::kHdv}}) {
          const Sample& smp = *track->at(t);
          VehicleRecord r;
          r.time_s = static_cast<double>(t - t_start) / 1000.0;
          r.vehicle_id = id;
          r.role = role;
          r.x_m = smp.s_m;
          r.y_m = smp.d_m;
          r.vx_mps = std::hypot(smp.vs_mps, smp.vd_mps);
          r.ax_mps2 = smp.acceleration_mps2;
          r.heading_rad = smp.heading_rad;
          r.yaw_rate_radps = smp.yaw_rate_radps;
          r.lane_index = smp.lane_index;
          r.length_m = smp.length_m;
          r.width_m = smp.width_m;
          rows.push_back(std::move(r));
        }
      }
      const std::string text = episode_csv(rows);
      conversion.episode_logs.emplace_back(name, text);
      EpisodeEntry entry;
      entry.index = static_cast<int>(manifest.episodes.size());
      entry.name = name;
      entry.status = "ok";
      entry.checksum = fnv1a_hex(text);
      entry.summary = {{"kind", "hdv_hdv"},
                       {"target_vehicle_id", target.vehicle_id},
                       {"ego_vehicle_id", neighbour.vehicle_id},
                       {"global_time_start_ms", t_start},
                       {"lane_change_time_s", static_cast<double>(t_c - t_start) / 1000.0},
                       {"duration_s", static_cast<double>(t_end - t_start) / 1000.0},
                       {"from_lane_index", ss[i - 1].lane_index},
                       {"to_lane_index", ss[i].lane_index}};
      manifest.episodes.push_back(std::move(entry));
      ++summary.episodes;
    }
  }

  // 6. road.json (straight road along +x) and manifest.json in the formats of a SUMO run.
  RoadGeometry road;
  road.reference = ReferenceLine({{s_min - 50.0, 0.0}, {s_max + 50.0, 0.0}});
  for (std::size_t i = 0; i < centres.size(); ++i) {
    road.lanes.push_back({static_cast<int>(i), lane_width_m, right_edge_local_x - centres[i].first, o.speed_limit_mps});
  }
  conversion.road_json = road.to_json();
  manifest.info.command = "import-ngsim";
  manifest.info.config_hash = source_hash;
  manifest.info.scenario = source_file_name;
  manifest.info.mode = "hdv_hdv";
  manifest.info.sumo_version = "none (NGSIM)";
  manifest.info.episodes_requested = static_cast<int>(manifest.episodes.size());
  return conversion;
}

}  // namespace iaplan::data
