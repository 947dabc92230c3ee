#include "iaplan/data/ngsim.hpp"

#include "ngsim_tracks.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/common/prediction.hpp"
#include "iaplan/common/road.hpp"
#include "iaplan/data/episode_csv.hpp"
#include "iaplan/data/run_output.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>

namespace iaplan::data {

namespace fs = std::filesystem;

namespace {

using namespace ngsim_detail;

/// One episode to write: a target track, its partner (the "ego") and the span of the CSV.
struct PairEpisode {
  int target = -1;
  int ego = -1;
  std::int64_t t_start = 0;
  std::int64_t t_end = 0;
  std::string name;
  nlohmann::json summary;
};

using PresentIndex = std::map<std::int64_t, std::vector<int>>;  // t_ms → track indices

/// --mode lane-change: one episode per debounced lane change, with the closest destination-lane neighbour at
/// the change as the ego.
std::vector<PairEpisode> lane_change_episodes(const std::vector<Track>& tracks, const PresentIndex& present,
                                              const NgsimImportOptions& o, NgsimImportSummary& summary) {
  const int settle = std::max(1, static_cast<int>(std::lround(o.settle_s * 1000.0 / kStep_ms)));
  std::vector<PairEpisode> out;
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
      for (int other : present.at(t_c)) {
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
      PairEpisode e;
      e.target = ti;
      e.ego = ego;
      e.t_start = std::max({t_c - static_cast<std::int64_t>(o.history_s * 1000.0), target.t0(), neighbour.t0()});
      e.t_end = std::min({t_c + static_cast<std::int64_t>(o.future_s * 1000.0), target.t1(), neighbour.t1()});
      if (static_cast<double>(e.t_end - e.t_start) / 1000.0 + 1e-9 < o.min_episode_s) {
        ++summary.skipped_short;
        continue;
      }
      char name[96];
      std::snprintf(name, sizeof(name), "ngsim_v%lld_t%lld", static_cast<long long>(target.vehicle_id),
                    static_cast<long long>(t_c));
      e.name = name;
      e.summary = {{"lane_change_time_s", static_cast<double>(t_c - e.t_start) / 1000.0},
                   {"from_lane_index", ss[i - 1].lane_index},
                   {"to_lane_index", ss[i].lane_index}};
      out.push_back(std::move(e));
    }
  }
  return out;
}

/// How the partner of a window was chosen (--mode all), in order of preference.
enum class Relation { kTargetLane, kLeader, kAdjacent, kFollower };

const char* to_string(Relation r) {
  switch (r) {
    case Relation::kTargetLane:
      return "target_lane";
    case Relation::kLeader:
      return "leader";
    case Relation::kAdjacent:
      return "adjacent";
    case Relation::kFollower:
      return "follower";
  }
  return "unknown";
}

struct Neighbour {
  int track = -1;
  Relation relation = Relation::kLeader;
};

/// Lateral rate at sample i from data up to i only: the mean d over the last 0.5 s minus the mean over the
/// 0.5 s one second earlier, per second (0 while there is not enough history).
double causal_lateral_rate(const std::vector<Sample>& ss, int i) {
  constexpr int kWindow = 5;  // 0.5 s
  constexpr int kLag = 10;    // 1 s
  if (i < kLag + kWindow - 1) return 0.0;
  double now = 0.0, before = 0.0;
  for (int k = 0; k < kWindow; ++k) {
    now += ss[i - k].d_m;
    before += ss[i - kLag - k].d_m;
  }
  return (now - before) / kWindow / (kLag * kStep_ms / 1000.0);
}

/// The most relevant other vehicle of target `ti` at its sample `i`, from the state at that instant: the
/// nearest vehicle in the adjacent lane the target moves towards (causal lateral rate over the threshold),
/// else its leader, else the nearest vehicle in either adjacent lane, else its follower; all within
/// max_ego_distance_m along the road.
Neighbour relevant_neighbour(const std::vector<Track>& tracks, const std::vector<int>& present, int ti, int i,
                             const NgsimImportOptions& o) {
  const Sample& me = tracks[ti].samples[static_cast<std::size_t>(i)];
  const double rate = causal_lateral_rate(tracks[ti].samples, i);
  const int towards = rate > o.lateral_rate_threshold_mps ? 1 : (rate < -o.lateral_rate_threshold_mps ? -1 : 0);
  Neighbour best[4];
  double best_gap[4] = {o.max_ego_distance_m, o.max_ego_distance_m, o.max_ego_distance_m, o.max_ego_distance_m};
  for (int other : present) {
    if (other == ti) continue;
    const Sample& s = *tracks[other].at(me.t_ms);
    const double ds = s.s_m - me.s_m;
    const int lane_offset = s.lane_index - me.lane_index;
    const auto consider = [&](Relation r) {
      const auto k = static_cast<std::size_t>(r);
      if (std::abs(ds) <= best_gap[k]) {
        best_gap[k] = std::abs(ds);
        best[k] = {other, r};
      }
    };
    if (towards != 0 && lane_offset == towards) consider(Relation::kTargetLane);
    if (lane_offset == 0 && ds > 0.0) consider(Relation::kLeader);
    if (std::abs(lane_offset) == 1) consider(Relation::kAdjacent);
    if (lane_offset == 0 && ds <= 0.0) consider(Relation::kFollower);
  }
  for (const auto& b : best) {
    if (b.track >= 0) return b;
  }
  return {};
}

/// --mode all: every vehicle as the target; its track is cut where its relevant neighbour changes, and each
/// run of one neighbour (at least min_segment_s) is an episode whose windows have their "now" inside the run.
std::vector<PairEpisode> all_vehicle_episodes(const std::vector<Track>& tracks, const PresentIndex& present,
                                              const NgsimImportOptions& o, NgsimImportSummary& summary) {
  const std::int64_t history_ms = static_cast<std::int64_t>(kHistoryPoints - 1) * 200;
  const std::int64_t future_ms = static_cast<std::int64_t>(kHorizonPoints) * 200;
  const int min_steps = std::max(1, static_cast<int>(std::lround(o.min_segment_s * 1000.0 / kStep_ms)));
  std::vector<PairEpisode> out;
  for (int ti = 0; ti < static_cast<int>(tracks.size()); ++ti) {
    const auto& ss = tracks[ti].samples;
    const int n = static_cast<int>(ss.size());
    std::vector<Neighbour> partner(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      partner[static_cast<std::size_t>(i)] = relevant_neighbour(tracks, present.at(ss[i].t_ms), ti, i, o);
      if (partner[static_cast<std::size_t>(i)].track < 0) ++summary.steps_without_neighbour;
    }
    for (int a = 0; a < n;) {
      int b = a;
      while (b + 1 < n &&
             partner[static_cast<std::size_t>(b) + 1].track == partner[static_cast<std::size_t>(a)].track) {
        ++b;
      }
      const int ego = partner[static_cast<std::size_t>(a)].track;
      const int first = a;
      a = b + 1;
      if (ego < 0) continue;
      if (b - first + 1 < min_steps) {
        ++summary.skipped_brief;
        continue;
      }
      std::map<std::string, int> relations;
      for (int i = first; i <= b; ++i) ++relations[to_string(partner[static_cast<std::size_t>(i)].relation)];
      PairEpisode e;
      e.target = ti;
      e.ego = ego;
      e.t_start = std::max({ss[first].t_ms - history_ms, tracks[ti].t0(), tracks[ego].t0()});
      e.t_end = std::min({ss[b].t_ms + future_ms, tracks[ti].t1(), tracks[ego].t1()});
      if (e.t_end - e.t_start < history_ms + future_ms) {
        ++summary.skipped_short;
        continue;
      }
      const auto main_relation = std::max_element(relations.begin(), relations.end(),
                                                  [](const auto& x, const auto& y) { return x.second < y.second; });
      for (const auto& [relation, steps] : relations) summary.steps_by_relation[relation] += steps;
      char name[112];
      std::snprintf(name, sizeof(name), "ngsim_v%lld_n%lld_t%lld", static_cast<long long>(tracks[ti].vehicle_id),
                    static_cast<long long>(tracks[ego].vehicle_id), static_cast<long long>(ss[first].t_ms));
      e.name = name;
      e.summary = {{"relation", main_relation->first},
                   {"relation_steps", relations},
                   {"segment_start_s", static_cast<double>(ss[first].t_ms - e.t_start) / 1000.0},
                   {"segment_end_s", static_cast<double>(ss[b].t_ms - e.t_start) / 1000.0}};
      out.push_back(std::move(e));
    }
  }
  return out;
}

/// Episode-log ids of the tracks as neighbours: "v<Vehicle_ID>", or "v<Vehicle_ID>_<k>" (k = 1, 2, ... in time
/// order) for the tracks of a Vehicle_ID that build_tracks split at gaps. Unique, since Vehicle_IDs are whole
/// numbers, and never kEgoId or kTargetId.
std::vector<std::string> neighbour_ids(const std::vector<Track>& tracks) {
  std::map<std::int64_t, int> tracks_of;
  for (const auto& t : tracks) ++tracks_of[t.vehicle_id];
  std::map<std::int64_t, int> seen;
  std::vector<std::string> ids;
  ids.reserve(tracks.size());
  for (const auto& t : tracks) {
    std::string id = "v" + std::to_string(t.vehicle_id);
    if (tracks_of[t.vehicle_id] > 1) id += "_" + std::to_string(++seen[t.vehicle_id]);
    ids.push_back(std::move(id));
  }
  return ids;
}

/// One row of the episode log: x = Local_Y, y = lateral offset from the right road edge; SUMO-like kinematic
/// vehicles (body-frame vy = 0, heading along the velocity).
VehicleRecord episode_row(const Sample& smp, double time_s, const std::string& id, Role role) {
  VehicleRecord r;
  r.time_s = time_s;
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
  return r;
}

/// What the neighbour rows of an episode need: the tracks present per instant, their ids, the range.
struct NeighbourSource {
  const PresentIndex& present;
  const std::vector<std::string>& ids;
  double range_m = 0.0;
};

/// What episode_text wrote besides the ego and the target.
struct NeighbourCount {
  std::int64_t rows = 0;
  std::int64_t vehicles = 0;  ///< distinct tracks
};

/// The episode log in the project's format, per 0.1 s step: the partner as the ego (role AV), the target as the
/// target (HDV), then every other track present within neighbour.range_m of the target along the road (BG, by
/// track index: the present index lists them in that order).
std::string episode_text(const PairEpisode& e, const std::vector<Track>& tracks, const NeighbourSource& neighbour,
                         NeighbourCount& count) {
  std::vector<VehicleRecord> rows;
  std::set<int> neighbours;
  for (std::int64_t t = e.t_start; t <= e.t_end; t += kStep_ms) {
    const double time_s = static_cast<double>(t - e.t_start) / 1000.0;
    const Sample& target = *tracks[e.target].at(t);
    rows.push_back(episode_row(*tracks[e.ego].at(t), time_s, kEgoId, Role::kAv));
    rows.push_back(episode_row(target, time_s, kTargetId, Role::kHdv));
    if (neighbour.range_m <= 0.0) continue;
    for (int other : neighbour.present.at(t)) {
      if (other == e.ego || other == e.target) continue;
      const Sample& smp = *tracks[other].at(t);
      if (std::abs(smp.s_m - target.s_m) > neighbour.range_m) continue;
      rows.push_back(episode_row(smp, time_s, neighbour.ids[static_cast<std::size_t>(other)], Role::kBackground));
      neighbours.insert(other);
      ++count.rows;
    }
  }
  count.vehicles = static_cast<std::int64_t>(neighbours.size());
  return episode_csv(rows);
}

/// Vehicle ids → part index (0 train, 1 validation, 2 test) by a seeded shuffle of the sorted ids (our own
/// Fisher–Yates over mt19937_64): the first round(f_train · n) train, the next round(f_val · n) validation.
std::map<std::int64_t, int> split_vehicles(const std::vector<Track>& tracks, const std::vector<double>& fractions,
                                           std::uint64_t seed) {
  std::set<std::int64_t> unique;
  for (const auto& t : tracks) unique.insert(t.vehicle_id);
  std::vector<std::int64_t> ids(unique.begin(), unique.end());
  std::mt19937_64 rng(seed);
  for (std::size_t i = ids.size(); i > 1; --i) std::swap(ids[i - 1], ids[rng() % i]);
  const auto n = static_cast<double>(ids.size());
  const auto n_train = static_cast<std::size_t>(std::llround(fractions[0] * n));
  const auto n_val = std::min(ids.size() - n_train, static_cast<std::size_t>(std::llround(fractions[1] * n)));
  std::map<std::int64_t, int> part;
  for (std::size_t i = 0; i < ids.size(); ++i) part[ids[i]] = i < n_train ? 0 : (i < n_train + n_val ? 1 : 2);
  return part;
}

/// One run directory in memory: the episode logs of `episodes` and their manifest.
/// With a neighbour range, each episode's summary records it and its neighbour counts (without one, the
/// manifest is that of the two-vehicle import); `neighbour_rows` adds the BG rows written.
NgsimRun make_run(const std::string& part, const std::vector<const PairEpisode*>& episodes,
                  const std::vector<Track>& tracks, const NeighbourSource& neighbour,
                  const std::string& source_file_name, const std::string& source_hash, const NgsimImportOptions& o,
                  std::int64_t& neighbour_rows) {
  NgsimRun run;
  run.part = part;
  Manifest& manifest = run.manifest;
  for (const PairEpisode* e : episodes) {
    NeighbourCount count;
    std::string text = episode_text(*e, tracks, neighbour, count);
    neighbour_rows += count.rows;
    EpisodeEntry entry;
    entry.index = static_cast<int>(manifest.episodes.size());
    entry.name = e->name;
    entry.status = "ok";
    entry.checksum = fnv1a_hex(text);
    entry.summary = {{"kind", "hdv_hdv"},
                     {"import_mode", o.mode},
                     {"group", "v" + std::to_string(tracks[e->target].vehicle_id)},
                     {"target_vehicle_id", tracks[e->target].vehicle_id},
                     {"ego_vehicle_id", tracks[e->ego].vehicle_id},
                     {"global_time_start_ms", e->t_start},
                     {"duration_s", static_cast<double>(e->t_end - e->t_start) / 1000.0}};
    if (o.neighbour_range_m > 0.0) {
      entry.summary["neighbour_range_m"] = o.neighbour_range_m;
      entry.summary["neighbour_rows"] = count.rows;
      entry.summary["neighbour_vehicles"] = count.vehicles;
    }
    entry.summary.update(e->summary);
    manifest.episodes.push_back(std::move(entry));
    run.episode_logs.emplace_back(e->name, std::move(text));
  }
  manifest.info.command = "import-ngsim";
  manifest.info.config_hash = source_hash;
  manifest.info.scenario = source_file_name;
  manifest.info.mode = "hdv_hdv";
  manifest.info.sumo_version = "none (NGSIM)";
  manifest.info.seed = o.split.empty() ? 0 : o.split_seed;
  manifest.info.episodes_requested = static_cast<int>(manifest.episodes.size());
  return run;
}

}  // namespace

std::vector<double> parse_split(const std::string& text) {
  std::vector<double> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || end != item.c_str() + item.size() || !std::isfinite(v) || v < 0.0) {
      throw InputError("--split '" + text + "': '" + item + "' is not a fraction >= 0");
    }
    out.push_back(v);
  }
  if (out.size() != 3 || std::abs(out[0] + out[1] + out[2] - 1.0) > 1e-6 || out[0] <= 0.0 || out[2] <= 0.0) {
    throw InputError("--split '" + text +
                     "': expected three fractions TRAIN,VALIDATION,TEST that sum to 1, with TRAIN and TEST > 0");
  }
  return out;
}

NgsimImportSummary import_ngsim(const fs::path& input, const fs::path& out, const NgsimImportOptions& o) {
  std::ifstream file(input, std::ios::binary);
  if (!file) throw InputError("cannot read NGSIM file '" + input.string() + "'");
  std::ostringstream text;
  text << file.rdbuf();
  const NgsimConversion c = convert_ngsim(parse_ngsim(text.str(), input.string()), input.string(),
                                          input.filename().string(), fnv1a_hex(text.str()), o);
  // Everything is computed before anything is written; the manifests go last (a directory with a manifest is
  // complete), split.json after them.
  for (const NgsimRun& run : c.runs) {
    const fs::path dir = out / run.part;
    for (const auto& [name, csv] : run.episode_logs) write_file_atomic(episode_csv_path(dir, name), csv);
    write_file_atomic(dir / "road.json", c.road_json);
    fs::create_directories(dir / "episodes");
  }
  for (const NgsimRun& run : c.runs) write_file_atomic(out / run.part / "manifest.json", run.manifest.to_json());
  if (!c.split_json.empty()) write_file_atomic(out / "split.json", c.split_json);
  return c.summary;
}

NgsimConversion convert_ngsim(const std::vector<NgsimRow>& rows, const std::string& source,
                              const std::string& source_file_name, const std::string& source_hash,
                              const NgsimImportOptions& o) {
  if (o.mode != "lane-change" && o.mode != "all") {
    throw InputError("import-ngsim: unknown --mode '" + o.mode + "' (lane-change or all)");
  }
  if (!o.split.empty() && o.split.size() != 3) throw InputError("import-ngsim: --split needs three fractions");
  if (!std::isfinite(o.neighbour_range_m) || o.neighbour_range_m < 0.0) {
    char range[32];
    std::snprintf(range, sizeof range, "%g", o.neighbour_range_m);
    throw InputError(std::string("import-ngsim: --neighbour-range ") + range +
                     " is not a distance >= 0 m (0: no neighbour rows)");
  }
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

  // 1. Road, tracks, kinematics, the time index for neighbour look-ups.
  const RoadApproximation approximation = approximate_road(rows, source);
  summary.lane_count = static_cast<int>(approximation.centres.size());
  summary.lane_width_m = approximation.lane_width_m;
  double s_min = 0.0, s_max = 0.0;
  std::vector<Track> tracks = build_tracks(rows, o, s_min, s_max);
  summary.vehicles = static_cast<std::int64_t>(tracks.size());
  derive_kinematics(tracks, approximation);
  PresentIndex present;  // track indices in increasing order per instant
  for (int i = 0; i < static_cast<int>(tracks.size()); ++i) {
    for (const auto& s : tracks[i].samples) present[s.t_ms].push_back(i);
  }
  const std::vector<std::string> track_ids = neighbour_ids(tracks);
  const NeighbourSource neighbour{present, track_ids, o.neighbour_range_m};

  // 2. Episodes of the mode.
  const std::vector<PairEpisode> episodes = o.mode == "all" ? all_vehicle_episodes(tracks, present, o, summary)
                                                            : lane_change_episodes(tracks, present, o, summary);
  summary.episodes = static_cast<std::int64_t>(episodes.size());

  // 3. road.json (straight road along +x), one run directory, or one per part of the vehicle split.
  RoadGeometry road;
  road.reference = ReferenceLine({{s_min - 50.0, 0.0}, {s_max + 50.0, 0.0}});
  for (std::size_t i = 0; i < approximation.centres.size(); ++i) {
    road.lanes.push_back({static_cast<int>(i), approximation.lane_width_m,
                          approximation.right_edge_local_x - approximation.centres[i].first, o.speed_limit_mps});
  }
  conversion.road_json = road.to_json();
  if (o.split.empty()) {
    std::vector<const PairEpisode*> all;
    for (const auto& e : episodes) all.push_back(&e);
    conversion.runs.push_back(
        make_run("", all, tracks, neighbour, source_file_name, source_hash, o, summary.neighbour_rows));
    return conversion;
  }
  const auto part_of = split_vehicles(tracks, o.split, o.split_seed);
  const char* names[3] = {"train", "validation", "test"};
  std::vector<const PairEpisode*> parts[3];
  nlohmann::json split = {{"seed", o.split_seed},
                          {"fractions", o.split},
                          {"input", source_file_name},
                          {"input_hash", source_hash},
                          {"mode", o.mode}};
  int cross_partner[3] = {0, 0, 0};
  for (const auto& e : episodes) {
    const int p = part_of.at(tracks[e.target].vehicle_id);
    parts[p].push_back(&e);
    if (part_of.at(tracks[e.ego].vehicle_id) != p) ++cross_partner[p];
  }
  for (int p = 0; p < 3; ++p) {
    nlohmann::json ids = nlohmann::json::array();
    for (const auto& [id, part] : part_of) {
      if (part == p) ids.push_back(id);
    }
    split["parts"][names[p]] = {{"vehicles", ids},
                                {"episodes", parts[p].size()},
                                {"episodes_with_partner_from_another_part", cross_partner[p]}};
    conversion.runs.push_back(
        make_run(names[p], parts[p], tracks, neighbour, source_file_name, source_hash, o, summary.neighbour_rows));
    summary.episodes_per_part[names[p]] = static_cast<std::int64_t>(parts[p].size());
    summary.vehicles_per_part[names[p]] = static_cast<std::int64_t>(ids.size());
  }
  conversion.split_json = split.dump(1) + "\n";
  return conversion;
}

}  // namespace iaplan::data
