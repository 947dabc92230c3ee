#include "iaplan/data/dataset.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/common/road.hpp"
#include "iaplan/data/episode_csv.hpp"
#include "iaplan/data/record.hpp"
#include "iaplan/data/run_output.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>
#include <map>

namespace iaplan::data {
namespace {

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

}  // namespace

int dataset_record_floats() { return layout::kRecordFloats; }

DatasetStats build_dataset(const fs::path& logs, const fs::path& out, const DatasetOptions& options) {
  const Manifest manifest = Manifest::read(logs);
  const fs::path road_path = logs / "road.json";
  const RoadGeometry road = RoadGeometry::from_json(read_file(road_path), road_path.string());
  const long stride = std::max(1L, step_of(options.stride_s));
  const long hist_steps = 2L * (kHistoryPoints - 1);  // 3 s at 0.1 s
  const long future_steps = 2L * kHorizonPoints;      // 5 s at 0.1 s
  const int record = dataset_record_floats();

  DatasetStats stats;
  std::string blob;
  nlohmann::json episodes = nlohmann::json::array();
  std::vector<float> rec(static_cast<std::size_t>(record));
  int ordinal = 0;
  for (const auto& e : manifest.episodes) {
    if (e.status != "ok" && !options.include_failed) {
      ++stats.episodes_skipped;
      continue;
    }
    const fs::path csv = episode_csv_path(logs, e.name);
    const auto rows = read_episode_csv(csv);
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
      t.by_step[step_of(r.time_s)] = r;
    }
    const std::string ego_id = tracks.count(kEgoId) ? std::string(kEgoId) : (av_count == 1 ? av_id : "");
    const std::string target_id = tracks.count(kTargetId) ? std::string(kTargetId) : (hdv_count == 1 ? hdv_id : "");
    if (ego_id.empty() || target_id.empty()) {
      throw InputError(csv.string() + ": cannot tell the ego and target vehicles apart (expected ids '" +
                       std::string(kEgoId) + "' and '" + kTargetId + "', or exactly one AV and one HDV row per step)");
    }
    const Track& ego = tracks.at(ego_id);
    const Track& target = tracks.at(target_id);
    const long first = std::max(ego.by_step.begin()->first, target.by_step.begin()->first);
    const long last = std::min(ego.by_step.rbegin()->first, target.by_step.rbegin()->first);
    const long first_sample = stats.samples;
    for (long k0 = first + hist_steps; k0 + future_steps <= last; k0 += stride) {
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
      const int target_lane = road.lane_at(target_now.d_m);
      scene.road = road.samples(std::min(ego_now.s_m, target_now.s_m) - kRoadBehind_m, origin, target_lane);
      const std::array<float, 4> meta = {static_cast<float>(ordinal), static_cast<float>(k0 * kLogStep_s),
                                         static_cast<float>(target_lane),
                                         static_cast<float>(road.lane_at(ego_now.d_m))};
      write_record(scene, ego_future, target_future, meta, rec.data());
      blob.append(reinterpret_cast<const char*>(rec.data()), rec.size() * sizeof(float));
      ++stats.samples;
    }
    const long count = stats.samples - first_sample;
    if (count == 0) {
      ++stats.episodes_skipped;
      continue;
    }
    nlohmann::json entry = {{"name", e.name},
                            {"first_sample", first_sample},
                            {"samples", count},
                            {"kind", manifest.info.mode == "hdv_hdv" ? "hdv_hdv" : "av_hdv"}};
    if (e.summary.contains("group")) entry["group"] = e.summary["group"];  // e.g. one NGSIM vehicle
    episodes.push_back(std::move(entry));
    ++stats.episodes_used;
    ++ordinal;
  }

  nlohmann::json meta;
  meta["format"] = "iaplan-dataset";
  meta["version"] = 1;
  meta["history_points"] = kHistoryPoints;
  meta["horizon_points"] = kHorizonPoints;
  meta["step_s"] = kPredictorStep_s;
  meta["road_points"] = kRoadPoints;
  meta["record_floats"] = record;
  nlohmann::json fl = nlohmann::json::array();
  for (const auto& f : layout::fields()) {
    fl.push_back({{"name", f.name}, {"shape", f.shape}, {"offset", f.offset}});
  }
  meta["fields"] = fl;
  meta["samples"] = stats.samples;
  meta["episodes"] = episodes;
  meta["stride_s"] = static_cast<double>(stride) * kLogStep_s;
  meta["source_logs"] = fs::absolute(logs).lexically_normal().string();
  meta["source_config_hash"] = manifest.info.config_hash;
  meta["source_seed"] = manifest.info.seed;
  meta["created_by"] = "iaplan dataset";
  // Samples first, meta last: a directory with meta.json is complete.
  write_file_atomic(out / "samples.f32", blob);
  write_file_atomic(out / "meta.json", meta.dump(1) + "\n");
  return stats;
}

}  // namespace iaplan::data
