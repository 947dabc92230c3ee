#include "iaplan/data/dataset.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/common/road.hpp"
#include "iaplan/data/episode_csv.hpp"
#include "iaplan/data/record.hpp"
#include "iaplan/data/run_output.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>

namespace iaplan::data {
namespace {

// Whether an episode summary has every (key, value) pair of `where` (see DatasetOptions::where).
bool summary_matches(const nlohmann::json& summary, const std::vector<std::pair<std::string, std::string>>& where) {
  for (const auto& [key, value] : where) {
    if (!summary.is_object() || !summary.contains(key)) return false;
    const nlohmann::json& v = summary[key];
    if ((v.is_string() ? v.get<std::string>() : v.dump()) != value) return false;
  }
  return true;
}

namespace fs = std::filesystem;

/// One vehicle's track indexed by step number (time / 0.1 s, rounded).
struct Track {
  std::map<long, VehicleRecord> by_step;
};

constexpr double kLogStep_s = 0.1;

long step_of(double t) { return std::lround(t / kLogStep_s); }

RoadState to_road(const RoadGeometry& road, const VehicleRecord& r) {
  const Frenet f = road.reference.to_frenet({r.x_m, r.y_m});
  const double course = r.heading_rad + std::atan2(r.vy_mps, std::max(std::abs(r.vx_mps), 0.1));
  const double speed = std::hypot(r.vx_mps, r.vy_mps);
  const double rel = course - road.reference.heading_rad(f.s_m);
  return {f.s_m, f.d_m, speed * std::cos(rel), speed * std::sin(rel)};
}

/// The target's neighbours at step k0 (every logged vehicle but the ego and the target, chosen by
/// select_neighbours) with their histories at the scene's instants; a step without a row is invalid.
void add_neighbours(const std::map<std::string, Track>& tracks, const std::string& ego_id, const std::string& target_id,
                    const RoadGeometry& road, long k0, const RoadState& target_now, int target_lane, double origin,
                    PredictionScene& scene) {
  std::vector<const Track*> others;
  std::vector<NeighbourCandidate> candidates;
  for (const auto& [id, track] : tracks) {
    if (id == ego_id || id == target_id) continue;
    const auto now = track.by_step.find(k0);
    if (now == track.by_step.end()) continue;
    const RoadState st = to_road(road, now->second);
    others.push_back(&track);
    candidates.push_back({st, road.lane_at(st.s_m, st.d_m)});
  }
  const std::vector<int> chosen = select_neighbours(target_now, target_lane, candidates);
  for (std::size_t n = 0; n < chosen.size(); ++n) {
    const Track& track = *others[static_cast<std::size_t>(chosen[n])];
    NeighbourHistory& out = scene.neighbours[n];
    for (int i = 0; i < kHistoryPoints; ++i) {
      const auto row = track.by_step.find(k0 - 2L * (kHistoryPoints - 1 - i));
      if (row == track.by_step.end()) continue;
      RoadState st = to_road(road, row->second);
      st.s_m -= origin;
      out.history[static_cast<std::size_t>(i)] = st;
      out.valid[static_cast<std::size_t>(i)] = true;
    }
  }
}

}  // namespace

int dataset_record_floats() { return layout::kRecordFloats; }

long long append_episode_windows(const std::vector<VehicleRecord>& rows, const RoadGeometry& road,
                                 const DatasetOptions& options, int ordinal, const std::string& name,
                                 std::vector<float>& records) {
  const long stride = std::max(1L, step_of(options.stride_s));
  const long hist_steps = 2L * (kHistoryPoints - 1);  // 3 s at 0.1 s
  const long future_steps = 2L * kHorizonPoints;      // 5 s at 0.1 s
  // 1. Tracks by step; the ego and the target.
  std::map<std::string, Track> tracks;
  std::string av_id;
  std::string hdv_id;
  int av_count = 0;
  int hdv_count = 0;
  for (const auto& r : rows) {
    auto& t = tracks[r.vehicle_id];
    if (t.by_step.empty()) {
      if (r.role == Role::kAv) {
        av_id = r.vehicle_id;
        ++av_count;
      } else if (r.role == Role::kHdv) {
        hdv_id = r.vehicle_id;
        ++hdv_count;
      }
    }
    if (!t.by_step.emplace(step_of(r.time_s), r).second) {
      char time[32];
      std::snprintf(time, sizeof time, "%.2f", r.time_s);
      throw InputError(name + ": vehicle '" + r.vehicle_id + "' has two rows at time_s " + time +
                       " (one row per vehicle per 0.1 s step expected)");
    }
  }
  const std::string ego_id = tracks.count(kEgoId) ? std::string(kEgoId) : (av_count == 1 ? av_id : "");
  const std::string target_id = tracks.count(kTargetId) ? std::string(kTargetId) : (hdv_count == 1 ? hdv_id : "");
  if (ego_id.empty() || target_id.empty()) {
    throw InputError(name + ": cannot tell the ego and target vehicles apart (expected ids '" + std::string(kEgoId) +
                     "' and '" + kTargetId + "', or exactly one AV and one HDV row per step)");
  }
  const Track& ego = tracks.at(ego_id);
  const Track& target = tracks.at(target_id);
  const long first = std::max(ego.by_step.begin()->first, target.by_step.begin()->first);
  const long last = std::min(ego.by_step.rbegin()->first, target.by_step.rbegin()->first);
  // 2. Windows every `stride` steps from the first complete history. A window needs a row of both vehicles
  //    at its own step, so only the ego's steps are candidates: the work is bounded by the rows, not by the
  //    time span (two rows 10^6 s apart are not 10^7 candidate windows).
  const long first_window = first + hist_steps;
  long long count = 0;
  for (auto it = ego.by_step.lower_bound(first_window); it != ego.by_step.end() && it->first + future_steps <= last;
       ++it) {
    const long k0 = it->first;
    if ((k0 - first_window) % stride != 0) {
      continue;
    }
    // Both tracks must be complete over the window (imported logs may have gaps).
    bool complete = true;
    for (long k = k0 - hist_steps; k <= k0 + future_steps && complete; k += 2) {
      complete = ego.by_step.count(k) != 0 && target.by_step.count(k) != 0;
    }
    if (!complete) {
      continue;
    }
    const RoadState ego_now = to_road(road, ego.by_step.at(k0));
    const RoadState target_now = to_road(road, target.by_step.at(k0));
    const double origin = ego_now.s_m;
    PredictionScene scene;
    for (int i = 0; i < kHistoryPoints; ++i) {
      const long k = k0 - 2L * (kHistoryPoints - 1 - i);
      for (auto [track, out] : {std::pair{&ego, &scene.av_history}, std::pair{&target, &scene.hdv_history}}) {
        RoadState st = to_road(road, track->by_step.at(k));
        st.s_m -= origin;
        (*out)[static_cast<std::size_t>(i)] = st;
      }
    }
    scene.av_history_valid.fill(true);  // both histories fully observed
    scene.hdv_history_valid.fill(true);
    PlanPath ego_future{};
    PredictedPath target_future{};
    for (int i = 1; i <= kHorizonPoints; ++i) {
      for (auto [track, out] : {std::pair{&ego, &ego_future}, std::pair{&target, &target_future}}) {
        const RoadState st = to_road(road, track->by_step.at(k0 + 2L * i));
        (*out)[static_cast<std::size_t>(i - 1)] = {st.s_m - origin, st.d_m};
      }
    }
    const int target_lane = road.lane_at(target_now.s_m, target_now.d_m);
    add_neighbours(tracks, ego_id, target_id, road, k0, target_now, target_lane, origin, scene);
    scene.road = road.samples(std::min(ego_now.s_m, target_now.s_m) - kRoadBehind_m, origin, target_lane);
    const std::array<float, 4> meta = {static_cast<float>(ordinal), static_cast<float>(k0 * kLogStep_s),
                                       static_cast<float>(target_lane),
                                       static_cast<float>(road.lane_at(ego_now.s_m, ego_now.d_m))};
    records.resize(records.size() + static_cast<std::size_t>(layout::kRecordFloats));
    write_record(scene, ego_future, target_future, meta, records.data() + records.size() - layout::kRecordFloats);
    ++count;
  }
  return count;
}

std::pair<std::string, std::string> parse_where(const std::string& text, const std::string& option) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size()) {
    throw InputError(option + ": '" + text + "': expected KEY=VALUE (an episode summary key of the run's " +
                     "manifest.json and its value, e.g. relation=leader)");
  }
  return {text.substr(0, eq), text.substr(eq + 1)};
}

DatasetStats build_dataset(const fs::path& logs, const fs::path& out, const DatasetOptions& options) {
  return build_dataset(std::vector<fs::path>{logs}, out, options);
}

namespace {

/// The windows of one run directory's usable episodes, appended to `records` and `episodes` (names prefixed
/// with `prefix` when several runs are pooled); counts in `stats`, `ordinal` the next episode's number.
void add_run(const fs::path& logs, const Manifest& manifest, const std::string& prefix, const DatasetOptions& options,
             DatasetStats& stats, int& ordinal, std::vector<float>& records, nlohmann::json& episodes) {
  const fs::path road_path = logs / "road.json";
  const RoadGeometry road = RoadGeometry::from_json(read_file(road_path), road_path.string());
  for (const auto& e : manifest.episodes) {
    if (e.status != "ok" && !options.include_failed) {
      ++stats.episodes_skipped;
      continue;
    }
    if (!summary_matches(e.summary, options.where)) {
      ++stats.episodes_filtered;
      continue;
    }
    const fs::path csv = episode_csv_path(logs, e.name);
    const std::string text = read_file(csv);
    // The manifest's checksum catches a log cut short at a line boundary, which parses cleanly.
    if (fnv1a_hex(text) != e.checksum) {
      throw InputError(csv.string() + ": checksum " + fnv1a_hex(text) + " does not match " + e.checksum + " in " +
                       (logs / "manifest.json").string() +
                       " (the log was truncated or modified after the run wrote it)");
    }
    const long long count =
        append_episode_windows(parse_episode_csv(text, csv.string()), road, options, ordinal, csv.string(), records);
    const long long first_sample = stats.samples;
    stats.samples += count;
    if (count == 0) {
      ++stats.episodes_skipped;
      continue;
    }
    nlohmann::json entry = {{"name", prefix + e.name},
                            {"first_sample", first_sample},
                            {"samples", count},
                            {"kind", manifest.info.mode == "hdv_hdv" ? "hdv_hdv" : "av_hdv"}};
    if (e.summary.contains("group")) {  // e.g. one NGSIM vehicle; distinct per run when pooling
      const nlohmann::json& group = e.summary["group"];
      entry["group"] = prefix.empty()
                           ? group
                           : nlohmann::json(prefix + (group.is_string() ? group.get<std::string>() : group.dump()));
    }
    episodes.push_back(std::move(entry));
    ++stats.episodes_used;
    ++ordinal;
  }
}

/// meta.json of a data set: the record layout, its episodes and where they came from.
nlohmann::json dataset_meta(const std::vector<fs::path>& runs, const std::vector<Manifest>& manifests,
                            const DatasetOptions& options, long stride, const DatasetStats& stats,
                            const nlohmann::json& episodes) {
  nlohmann::json meta;
  meta["format"] = "iaplan-dataset";
  meta["version"] = layout::kFormatVersion;
  meta["max_neighbours"] = kMaxNeighbours;
  meta["history_points"] = kHistoryPoints;
  meta["horizon_points"] = kHorizonPoints;
  meta["step_s"] = kPredictorStep_s;
  meta["road_points"] = kRoadPoints;
  meta["record_floats"] = dataset_record_floats();
  nlohmann::json fl = nlohmann::json::array();
  for (const auto& f : layout::fields()) {
    fl.push_back({{"name", f.name}, {"shape", f.shape}, {"offset", f.offset}});
  }
  meta["fields"] = fl;
  meta["samples"] = stats.samples;
  meta["episodes"] = episodes;
  meta["stride_s"] = static_cast<double>(stride) * kLogStep_s;
  if (runs.size() == 1) {
    meta["source_logs"] = fs::absolute(runs.front()).lexically_normal().string();
    meta["source_config_hash"] = manifests.front().info.config_hash;
    meta["source_seed"] = manifests.front().info.seed;
  } else {
    nlohmann::json sources = nlohmann::json::array();
    for (std::size_t k = 0; k < runs.size(); ++k) {
      sources.push_back({{"logs", fs::absolute(runs[k]).lexically_normal().string()},
                         {"config_hash", manifests[k].info.config_hash},
                         {"seed", manifests[k].info.seed}});
    }
    meta["source_logs"] = sources;
  }
  if (!options.where.empty()) {
    nlohmann::json w = nlohmann::json::object();
    for (const auto& [key, value] : options.where) w[key] = value;
    meta["where"] = w;
  }
  meta["created_by"] = "iaplan dataset";
  return meta;
}

}  // namespace

DatasetStats build_dataset(const std::vector<fs::path>& runs, const fs::path& out, const DatasetOptions& options) {
  if (runs.empty()) {
    throw InputError("dataset: no run directory given");
  }
  const long stride = std::max(1L, step_of(options.stride_s));
  DatasetStats stats;
  std::vector<float> records;
  nlohmann::json episodes = nlohmann::json::array();
  int ordinal = 0;
  std::vector<Manifest> manifests;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    manifests.push_back(Manifest::read(runs[k]));
    const std::string prefix = runs.size() > 1 ? std::to_string(k + 1) + "/" : std::string();
    add_run(runs[k], manifests.back(), prefix, options, stats, ordinal, records, episodes);
  }
  if (!options.where.empty() && stats.episodes_used == 0) {
    std::string filter;
    for (const auto& [key, value] : options.where) filter += (filter.empty() ? "" : ", ") + key + "=" + value;
    throw InputError("dataset: no usable episode of " +
                     std::to_string(stats.episodes_filtered + stats.episodes_used + stats.episodes_skipped) + " in " +
                     (runs.front() / "manifest.json").string() + (runs.size() > 1 ? " and the other runs" : "") +
                     " matches --where " + filter);
  }
  std::string blob(records.size() * sizeof(float), '\0');
  std::memcpy(blob.data(), records.data(), blob.size());
  const nlohmann::json meta = dataset_meta(runs, manifests, options, stride, stats, episodes);
  // Samples first, meta last: a directory with meta.json is complete.
  write_file_atomic(out / "samples.f32", blob);
  write_file_atomic(out / "meta.json", meta.dump(1) + "\n");
  return stats;
}

}  // namespace iaplan::data
