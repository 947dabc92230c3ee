#include "iaplan/predict/dataset.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/common/json_read.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <sstream>

namespace iaplan::predict {

namespace fs = std::filesystem;
using nlohmann::json;

static_assert(layout::kRecordFloatsV1 == 432 && layout::kRecordFloats == 1072,
              "record layout must match docs/dataset_format.md");

namespace {

/// Floats per record of a format version (1: without the neighbour fields).
int record_floats_of(std::int64_t version) { return version == 1 ? layout::kRecordFloatsV1 : layout::kRecordFloats; }
constexpr std::int64_t kMaxSamples = std::int64_t{1} << 40;  // 1.9 PB of records: no product overflows

/// "target_future[12][1]" for float `offset` of a record.
std::string field_at(int offset) {
  for (const auto& f : layout::fields()) {
    int size = 1;
    for (int d : f.shape) size *= d;
    if (offset >= f.offset && offset < f.offset + size) {
      std::string name = f.name;
      int rest = offset - f.offset;
      for (std::size_t d = 0; d < f.shape.size(); ++d) {
        int stride = 1;
        for (std::size_t e = d + 1; e < f.shape.size(); ++e) stride *= f.shape[e];
        name += "[" + std::to_string(rest / stride) + "]";
        rest %= stride;
      }
      return name;
    }
  }
  return "float " + std::to_string(offset);
}

/// meta.json → episodes, the sample count and the format version, every key checked (json_read names key,
/// value and expectation).
Dataset parse_meta(const std::string& text, const std::string& meta_name, std::int64_t& samples,
                   std::int64_t& version) {
  namespace jr = json_read;
  json meta;
  try {
    meta = json::parse(text);
  } catch (const json::exception& e) {
    throw InputError(meta_name + ": not valid JSON: " + e.what());
  }
  jr::object(meta, meta_name);
  const std::string format = jr::string(meta, "format", meta_name);
  if (format != "iaplan-dataset") {
    throw InputError(meta_name + ": 'format' is '" + format + "', expected 'iaplan-dataset'");
  }
  version = jr::integer(meta, "version", meta_name, 0, std::numeric_limits<std::int64_t>::max());
  if (version != 1 && version != layout::kFormatVersion) {
    throw InputError(meta_name + ": unsupported version " + std::to_string(version) + " (this build reads 1 and " +
                     std::to_string(layout::kFormatVersion) + "; rebuild the data set with `iaplan dataset` from " +
                     "its run directories)");
  }
  const int record_floats = record_floats_of(version);
  const auto expect = [&](const char* key, double value) {
    const double found = jr::number(meta, key, meta_name, -std::numeric_limits<double>::infinity(),
                                    std::numeric_limits<double>::infinity());
    if (std::abs(found - value) > 1e-9) {
      char expected[32];
      std::snprintf(expected, sizeof expected, "%g", value);
      throw InputError(meta_name + ": '" + key + "' is " + meta.at(key).dump() + ", this build expects " + expected);
    }
  };
  expect("history_points", kHistoryPoints);
  expect("horizon_points", kHorizonPoints);
  expect("step_s", kPredictorStep_s);
  expect("road_points", kRoadPoints);
  expect("record_floats", record_floats);
  if (version >= 2) expect("max_neighbours", kMaxNeighbours);
  if (meta.contains("fields")) {
    const json& fields = jr::array(meta, "fields", meta_name);
    for (const auto& spec : version == 1 ? layout::fields_v1() : layout::fields()) {
      const auto it = std::find_if(fields.begin(), fields.end(), [&](const json& f) {
        return f.is_object() && f.contains("name") && f.at("name") == spec.name;
      });
      if (it == fields.end()) {
        throw InputError(meta_name + ": field '" + spec.name + "' missing from 'fields'");
      }
      const std::string where = meta_name + ": field '" + spec.name + "'";
      const json shape = jr::array(*it, "shape", where);
      if (jr::integer(*it, "offset", where, 0, record_floats) != spec.offset || shape != json(spec.shape)) {
        throw InputError(where + " has offset/shape " + it->at("offset").dump() + "/" + shape.dump() + ", expected " +
                         std::to_string(spec.offset) + "/" + json(spec.shape).dump());
      }
    }
  }
  samples = jr::integer(meta, "samples", meta_name, 0, kMaxSamples);
  Dataset data;
  std::int64_t next = 0;
  const json& episodes = jr::array(meta, "episodes", meta_name);
  for (std::size_t i = 0; i < episodes.size(); ++i) {
    const std::string where = meta_name + ": episodes[" + std::to_string(i) + "]";
    DatasetEpisode ep;
    ep.name = jr::string(episodes[i], "name", where);
    ep.first_sample = jr::integer(episodes[i], "first_sample", where, 0, kMaxSamples);
    if (ep.first_sample != next) {
      throw InputError(where + " ('" + ep.name + "') starts at sample " + std::to_string(ep.first_sample) +
                       ", expected " + std::to_string(next) + " (episodes must be contiguous and in order)");
    }
    ep.samples = jr::integer(episodes[i], "samples", where, 0, samples - next);  // never past 'samples'
    ep.kind = jr::string_or(episodes[i], "kind", where, "unknown");
    ep.group = jr::string_or(episodes[i], "group", where, ep.name);
    next += ep.samples;
    data.episodes.push_back(std::move(ep));
  }
  if (next != samples) {
    throw InputError(meta_name + ": episodes cover " + std::to_string(next) + " samples but 'samples' is " +
                     std::to_string(samples));
  }
  return data;
}

/// Checks that `bytes` bytes hold exactly `samples` records of `floats` floats (no multiplication: no overflow).
void check_size(std::uint64_t bytes, std::int64_t samples, int floats, const std::string& samples_name) {
  const std::uint64_t record_bytes = static_cast<std::uint64_t>(floats) * sizeof(float);
  if (bytes % record_bytes != 0 || bytes / record_bytes != static_cast<std::uint64_t>(samples)) {
    throw InputError(samples_name + ": size " + std::to_string(bytes) + " bytes, expected " +
                     std::to_string(static_cast<std::uint64_t>(samples) * record_bytes) + " (" +
                     std::to_string(samples) + " records of " + std::to_string(floats) +
                     " float32, as meta.json says)");
  }
}

/// Copies the records and rejects NaN and infinity, naming the record, its episode and the field. Records of
/// format version 1 (`floats` = kRecordFloatsV1) are widened: their neighbour slots are empty (all invalid).
void decode_records(Dataset& data, const std::string& raw, int floats, const std::string& samples_name) {
  const std::size_t n = raw.size() / (sizeof(float) * static_cast<std::size_t>(floats));
  data.records.assign(n * layout::kRecordFloats, 0.0f);
  for (std::size_t r = 0; r < n; ++r) {
    std::memcpy(data.records.data() + r * layout::kRecordFloats, raw.data() + r * floats * sizeof(float),
                static_cast<std::size_t>(floats) * sizeof(float));
  }
  for (std::size_t i = 0; i < data.records.size(); ++i) {
    if (!std::isfinite(data.records[i])) {
      const auto record = static_cast<std::int64_t>(i / layout::kRecordFloats);
      std::string episode;
      for (const auto& e : data.episodes) {
        if (record >= e.first_sample && record < e.first_sample + e.samples) episode = e.name;
      }
      throw InputError(samples_name + ": record " + std::to_string(record) + " (episode '" + episode + "'), field " +
                       field_at(static_cast<int>(i % layout::kRecordFloats)) + ": non-finite value " +
                       std::to_string(data.records[i]));
    }
  }
}

}  // namespace

Dataset read_dataset(const fs::path& dir) {
  const fs::path meta_path = dir / "meta.json";
  const fs::path samples_path = dir / "samples.f32";
  if (!fs::is_directory(dir)) {
    throw InputError("dataset directory '" + dir.string() + "' does not exist");
  }
  std::int64_t samples = 0;
  std::int64_t version = 0;
  Dataset data = parse_meta(read_file(meta_path), meta_path.string(), samples, version);
  data.source = dir.string();
  std::error_code ec;
  const auto bytes = fs::file_size(samples_path, ec);
  if (ec) {
    throw InputError("cannot read dataset file '" + samples_path.string() + "'");
  }
  const int floats = record_floats_of(version);
  check_size(bytes, samples, floats, samples_path.string());  // before reading a file of the wrong size
  decode_records(data, read_file(samples_path), floats, samples_path.string());
  return data;
}

Dataset parse_dataset(const std::string& meta_text, const std::string& samples_bytes, const std::string& meta_name,
                      const std::string& samples_name) {
  std::int64_t samples = 0;
  std::int64_t version = 0;
  Dataset data = parse_meta(meta_text, meta_name, samples, version);
  const int floats = record_floats_of(version);
  check_size(samples_bytes.size(), samples, floats, samples_name);
  decode_records(data, samples_bytes, floats, samples_name);
  return data;
}

void write_dataset(const fs::path& dir, const Dataset& data, const std::string& created_by) {
  json fields = json::array();
  for (const auto& spec : layout::fields()) {
    fields.push_back({{"name", spec.name}, {"shape", spec.shape}, {"offset", spec.offset}});
  }
  json episodes = json::array();
  for (const auto& e : data.episodes) {
    json entry = {{"name", e.name}, {"first_sample", e.first_sample}, {"samples", e.samples}, {"kind", e.kind}};
    if (!e.group.empty() && e.group != e.name) entry["group"] = e.group;
    episodes.push_back(std::move(entry));
  }
  const json meta = {{"format", "iaplan-dataset"},
                     {"version", layout::kFormatVersion},
                     {"max_neighbours", kMaxNeighbours},
                     {"history_points", kHistoryPoints},
                     {"horizon_points", kHorizonPoints},
                     {"step_s", kPredictorStep_s},
                     {"road_points", kRoadPoints},
                     {"record_floats", layout::kRecordFloats},
                     {"fields", fields},
                     {"samples", data.samples()},
                     {"episodes", episodes},
                     {"source_logs", data.source},
                     {"created_by", created_by}};
  std::string raw(data.records.size() * sizeof(float), '\0');
  std::memcpy(raw.data(), data.records.data(), raw.size());
  write_file_atomic(dir / "samples.f32", raw);
  write_file_atomic(dir / "meta.json", meta.dump(1) + "\n");
}

Dataset select_episodes(const Dataset& data, const std::vector<int>& episode_indices) {
  Dataset out;
  out.source = data.source;
  for (int idx : episode_indices) {
    DatasetEpisode ep = data.episodes.at(static_cast<std::size_t>(idx));
    const auto begin = data.records.begin() + ep.first_sample * layout::kRecordFloats;
    out.records.insert(out.records.end(), begin, begin + ep.samples * layout::kRecordFloats);
    ep.first_sample = out.samples() - ep.samples;
    out.episodes.push_back(std::move(ep));
  }
  return out;
}

EpisodeSplit split_episodes(int episode_count, double validation_fraction, std::uint64_t seed) {
  std::vector<int> order(static_cast<std::size_t>(episode_count));
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(seed);
  // Fisher-Yates with our own index draw: std::shuffle's sequence is library-specific.
  for (int i = episode_count - 1; i > 0; --i) {
    const int j = static_cast<int>(rng() % static_cast<std::uint64_t>(i + 1));
    std::swap(order[i], order[j]);
  }
  int n_val = static_cast<int>(std::lround(validation_fraction * episode_count));
  if (episode_count >= 2) {
    n_val = std::clamp(n_val, 1, episode_count - 1);
  } else {
    n_val = 0;
  }
  EpisodeSplit split;
  split.validation.assign(order.begin(), order.begin() + n_val);
  split.train.assign(order.begin() + n_val, order.end());
  std::sort(split.validation.begin(), split.validation.end());
  std::sort(split.train.begin(), split.train.end());
  return split;
}

EpisodeSplit split_episode_groups(const Dataset& data, double validation_fraction, std::uint64_t seed) {
  std::vector<std::string> groups;
  std::map<std::string, int> group_index;
  std::vector<int> group_of;
  for (const auto& e : data.episodes) {
    const std::string& g = e.group.empty() ? e.name : e.group;
    const auto inserted = group_index.emplace(g, static_cast<int>(groups.size()));
    if (inserted.second) groups.push_back(g);
    group_of.push_back(inserted.first->second);
  }
  const EpisodeSplit by_group = split_episodes(static_cast<int>(groups.size()), validation_fraction, seed);
  std::vector<bool> is_validation(groups.size(), false);
  for (int g : by_group.validation) is_validation[static_cast<std::size_t>(g)] = true;
  EpisodeSplit split;
  for (std::size_t i = 0; i < group_of.size(); ++i) {
    (is_validation[static_cast<std::size_t>(group_of[i])] ? split.validation : split.train)
        .push_back(static_cast<int>(i));
  }
  return split;
}

std::string dataset_checksum(const Dataset& data) {
  std::string bytes(data.records.size() * sizeof(float), '\0');
  std::memcpy(bytes.data(), data.records.data(), bytes.size());
  for (const auto& e : data.episodes) {
    bytes += e.name + '\n' + std::to_string(e.samples) + '\n' + (e.group.empty() ? e.name : e.group) + '\n';
  }
  return fnv1a_hex(bytes);
}

PredictionScene scene_of(const Dataset& data, std::int64_t i) {
  const float* r = data.record(i);
  PredictionScene scene;
  for (std::ptrdiff_t k = 0; k < kHistoryPoints; ++k) {
    const float* e = r + layout::kEgoHistory + 4 * k;
    const float* t = r + layout::kTargetHistory + 4 * k;
    scene.av_history[k] = {e[0], e[1], e[2], e[3]};
    scene.hdv_history[k] = {t[0], t[1], t[2], t[3]};
    scene.av_history_valid[k] = r[layout::kEgoHistoryValid + k] > 0.5f;
    scene.hdv_history_valid[k] = r[layout::kTargetHistoryValid + k] > 0.5f;
  }
  for (std::ptrdiff_t k = 0; k < kRoadPoints; ++k) {
    const float* p = r + layout::kRoad + layout::kRoadFloats * k;
    scene.road[k] = {p[0], p[1], p[2], p[3], p[4], p[5], r[layout::kRoadValid + k] > 0.5f};
  }
  for (std::ptrdiff_t n = 0; n < kMaxNeighbours; ++n) {
    for (std::ptrdiff_t k = 0; k < kHistoryPoints; ++k) {
      const float* q = r + layout::kNeighbourHistory + (n * kHistoryPoints + k) * 4;
      scene.neighbours[n].history[k] = {q[0], q[1], q[2], q[3]};
      scene.neighbours[n].valid[k] = r[layout::kNeighbourValid + n * kHistoryPoints + k] > 0.5f;
    }
  }
  return scene;
}

PlanPath ego_future_of(const Dataset& data, std::int64_t i) {
  const float* r = data.record(i) + layout::kEgoFuture;
  PlanPath p;
  for (std::ptrdiff_t k = 0; k < kHorizonPoints; ++k) p[k] = {r[2 * k], r[2 * k + 1]};
  return p;
}

PredictedPath target_future_of(const Dataset& data, std::int64_t i) {
  const float* r = data.record(i) + layout::kTargetFuture;
  PredictedPath p;
  for (std::ptrdiff_t k = 0; k < kHorizonPoints; ++k) p[k] = {r[2 * k], r[2 * k + 1]};
  return p;
}

namespace {

struct Track {
  std::vector<double> s, d, vs, vd;
};

double uniform(std::mt19937_64& rng, double lo, double hi) {
  // Our own mapping (std::uniform_real_distribution differs between standard libraries).
  return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0));
}

}  // namespace

namespace {

struct SyntheticTracks {
  Track ego, tgt;
  Track leader;  ///< empty without SyntheticOptions::target_leader
};

/// One synthetic episode's tracks (the ego's lane in `ego_lane`): the ego keeps its lane with
/// piecewise-constant acceleration, the target merges in behind it and follows it; with `target_leader` the
/// target also follows its own lane's leader (random piecewise-constant acceleration) until it merges.
SyntheticTracks synthetic_tracks(std::mt19937_64& rng, const SyntheticOptions& o, int steps, int& ego_lane) {
  constexpr double dt = kPredictorStep_s;
  const bool av = o.kind == "av_hdv";
  const double gap_gain = av ? 0.2 : 0.35;
  const double speed_gain = av ? 0.6 : 0.9;
  // 1. Ego: keeps its lane, piecewise-constant acceleration redrawn at random instants.
  ego_lane = static_cast<int>(rng() % static_cast<std::uint64_t>(o.lanes));
  const int side = ego_lane == 0 ? 1 : (ego_lane == o.lanes - 1 ? -1 : (rng() % 2 ? 1 : -1));
  const int target_lane0 = ego_lane + side;
  Track ego, tgt;
  double s_e = 0.0, v_e = uniform(rng, 18.0, 26.0), a_e = 0.0, next_change = 0.0;
  double s_t = uniform(rng, -35.0, 5.0), v_t = v_e + uniform(rng, -3.0, 3.0);
  const double d_e = (ego_lane + 0.5) * o.lane_width_m;
  const double d_from = (target_lane0 + 0.5) * o.lane_width_m;
  const double lc_duration_s = uniform(rng, 3.0, 4.5);
  const double gap_needed_m = av ? uniform(rng, 12.0, 22.0) : uniform(rng, 6.0, 14.0);
  const double time_gap_s = av ? uniform(rng, 1.4, 2.0) : uniform(rng, 0.8, 1.4);
  double lc_start = -1.0;
  // The leader is drawn only with target_leader, so episodes without one keep their draws and tracks.
  Track lead;
  double s_l = 0.0, v_l = 0.0, a_l = 0.0, next_change_l = 0.0;
  double merge_after_s = 1.0;
  const int reaction_steps = static_cast<int>(std::lround(o.leader_reaction_s / dt));
  if (o.target_leader) {
    s_l = s_t + uniform(rng, 15.0, 30.0);
    v_l = v_t + uniform(rng, -3.0, 1.0);
    merge_after_s = uniform(rng, 5.0, 10.0);  // the target stays behind its leader for a while
  }
  for (int k = 0; k < steps; ++k) {
    const double t = k * dt;
    if (t >= next_change) {
      a_e = uniform(rng, -2.0, 2.0);
      next_change = t + uniform(rng, 1.0, 3.0);
    }
    if (o.target_leader && t >= next_change_l) {
      a_l = uniform(rng, -2.5, 2.0);
      next_change_l = t + uniform(rng, 1.0, 3.0);
    }
    // 2. Target: merges behind the ego once the ego is far enough ahead.
    if (lc_start < 0.0 && t > merge_after_s && s_e - s_t > gap_needed_m) lc_start = t;
    double d_t = d_from, vd_t = 0.0;
    if (lc_start >= 0.0) {
      const double x = std::clamp((t - lc_start) / lc_duration_s, 0.0, 1.0);
      const double h = d_e - d_from;
      d_t = d_from + h * (10 * x * x * x - 15 * x * x * x * x + 6 * x * x * x * x * x);
      if (x < 1.0) vd_t = h * (30 * x * x - 60 * x * x * x + 30 * x * x * x * x) / lc_duration_s;
    }
    ego.s.push_back(s_e);
    ego.d.push_back(d_e);
    ego.vs.push_back(v_e);
    ego.vd.push_back(0.0);
    tgt.s.push_back(s_t);
    tgt.d.push_back(d_t);
    tgt.vs.push_back(v_t);
    tgt.vd.push_back(vd_t);
    // 3. Car following towards a time gap behind the ego, reacting to the ego's speed.
    const double desired_gap = 5.0 + time_gap_s * v_t;
    double a_t = gap_gain * (s_e - s_t - desired_gap) + speed_gain * (v_e - v_t);
    if (o.target_leader) {
      lead.s.push_back(s_l);
      lead.d.push_back(d_from);
      lead.vs.push_back(v_l);
      lead.vd.push_back(0.0);
      // Before its merge the target follows its own leader instead, with a reaction time: it answers the
      // state of both vehicles leader_reaction_s ago. Without the delay the target's own history would
      // reveal everything its leader does (its acceleration a function of the leader's state now), and the
      // leader's history would add nothing a pairwise model cannot infer.
      const auto then = static_cast<std::size_t>(std::max(0, k - reaction_steps));
      if (lc_start < 0.0) {
        const double gap_then = lead.s[then] - tgt.s[then] - (5.0 + time_gap_s * tgt.vs[then]);
        a_t = gap_gain * gap_then + speed_gain * (lead.vs[then] - tgt.vs[then]);
      }
      if (v_l + a_l * dt < 5.0 || v_l + a_l * dt > 33.0) a_l = 0.0;
      s_l += v_l * dt + 0.5 * a_l * dt * dt;
      v_l += a_l * dt;
    }
    a_t = std::clamp(a_t, -4.0, 2.5);
    if (v_e + a_e * dt < 8.0 || v_e + a_e * dt > 33.0) a_e = 0.0;
    s_e += v_e * dt + 0.5 * a_e * dt * dt;
    v_e += a_e * dt;
    s_t += v_t * dt + 0.5 * a_t * dt * dt;
    v_t = std::max(0.0, v_t + a_t * dt);
  }
  return {ego, tgt, lead};
}

/// The episode's windows (history k-15..k, steps before 0 invalid and padded; future k+1..k+25) appended to
/// `data` as episode `ep`.
void append_synthetic_windows(const SyntheticTracks& tracks, const SyntheticOptions& o, int ep, int ego_lane, int steps,
                              Dataset& data) {
  const Track& ego = tracks.ego;
  const Track& tgt = tracks.tgt;
  const Track& lead = tracks.leader;
  constexpr double dt = kPredictorStep_s;
  const double road_length_m = 420.0;
  DatasetEpisode episode;
  char name[32];
  std::snprintf(name, sizeof(name), "syn%06d", ep);
  episode.name = name;
  episode.kind = o.kind;
  episode.first_sample = data.samples();
  for (int k = 10; k + kHorizonPoints < steps; k += std::max(1, o.window_stride)) {
    const double origin = ego.s[k];
    PredictionScene scene;
    for (int h = 0; h < kHistoryPoints; ++h) {
      const int j = k - (kHistoryPoints - 1) + h;
      const int jj = std::max(j, 0);
      scene.av_history[h] = {ego.s[jj] - origin, ego.d[jj], ego.vs[jj], ego.vd[jj]};
      scene.hdv_history[h] = {tgt.s[jj] - origin, tgt.d[jj], tgt.vs[jj], tgt.vd[jj]};
      scene.av_history_valid[h] = j >= 0;
      scene.hdv_history_valid[h] = j >= 0;
      // A neighbour is in the scene when it is within range of the target now (select_neighbours' rule).
      if (!lead.s.empty() && std::abs(lead.s[k] - tgt.s[k]) <= kNeighbourRange_m) {
        scene.neighbours[0].history[h] = {lead.s[jj] - origin, lead.d[jj], lead.vs[jj], lead.vd[jj]};
        scene.neighbours[0].valid[h] = j >= 0;
      }
    }
    const double rear = std::min(ego.s[k], tgt.s[k]) - kRoadBehind_m;
    const int target_lane = static_cast<int>(std::floor(tgt.d[k] / o.lane_width_m));
    for (int p = 0; p < kRoadPoints; ++p) {
      const double s_world = rear + p * kRoadSpacing_m;
      scene.road[p] = {s_world - origin,         (target_lane + 0.5) * o.lane_width_m,
                       o.lanes * o.lane_width_m, 0.0,
                       o.speed_limit_mps,        0.0,
                       s_world <= road_length_m};
    }
    PlanPath plan;
    PredictedPath future;
    for (int f = 0; f < kHorizonPoints; ++f) {
      plan[f] = {ego.s[k + 1 + f] - origin, ego.d[k + 1 + f]};
      future[f] = {tgt.s[k + 1 + f] - origin, tgt.d[k + 1 + f]};
    }
    data.records.resize(data.records.size() + layout::kRecordFloats);
    write_record(scene, plan, future,
                 {static_cast<float>(ep), static_cast<float>(k * dt), static_cast<float>(target_lane),
                  static_cast<float>(ego_lane)},
                 data.records.data() + data.records.size() - layout::kRecordFloats);
  }
  episode.samples = data.samples() - episode.first_sample;
  data.episodes.push_back(episode);
}

}  // namespace

Dataset make_synthetic_dataset(const SyntheticOptions& o) {
  const int steps = static_cast<int>(std::lround(o.duration_s / kPredictorStep_s)) + 1;
  if (!(o.leader_reaction_s >= 0.0 && o.leader_reaction_s <= 2.0)) {
    std::ostringstream msg;
    msg << "synthetic dataset: leader reaction time " << o.leader_reaction_s << " s is not in [0, 2] s";
    throw InputError(msg.str());
  }
  if (o.kind != "hdv_hdv" && o.kind != "av_hdv") {
    throw InputError("synthetic dataset: unknown kind '" + o.kind + "' (hdv_hdv or av_hdv)");
  }
  Dataset data;
  data.source = "synthetic(seed=" + std::to_string(o.seed) + ", kind=" + o.kind + ")";
  std::mt19937_64 rng(o.seed);
  for (int ep = 0; ep < o.episodes; ++ep) {
    int ego_lane = 0;
    const SyntheticTracks tracks = synthetic_tracks(rng, o, steps, ego_lane);
    append_synthetic_windows(tracks, o, ep, ego_lane, steps, data);
  }
  return data;
}

}  // namespace iaplan::predict
