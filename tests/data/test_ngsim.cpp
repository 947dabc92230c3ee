// import-ngsim on small files written here, in both NGSIM forms.
#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/common/road.hpp"
#include "iaplan/data/dataset.hpp"
#include "iaplan/data/episode_csv.hpp"
#include "iaplan/data/ngsim.hpp"
#include "iaplan/data/run_output.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

namespace fs = std::filesystem;
using namespace iaplan;
using namespace iaplan::data;

namespace {

constexpr double kFt = 0.3048;

struct Row {
  int id, frame;
  long long time_ms;
  double x_ft, y_ft, vel_fps;
  int lane;
};

/// Three vehicles on a 3-lane road (12 ft lanes; NGSIM lane 1 is leftmost, centres at 6, 18, 30 ft).
/// Vehicle 1 changes from lane 2 to lane 1 around t = 6 s; vehicle 2 drives in lane 1, 20 ft behind, with
/// three missing frames; vehicle 3 keeps lane 3 and has a 2 s hole (its track is split there).
std::vector<Row> scenario() {
  std::vector<Row> rows;
  const long long t0 = 1118846979700;
  for (int f = 0; f < 120; ++f) {
    const double t = f * 0.1;
    const double u = std::clamp((t - 4.5) / 3.0, 0.0, 1.0);
    const double x1 = 18.0 - 12.0 * (10 * u * u * u - 15 * u * u * u * u + 6 * u * u * u * u * u);
    rows.push_back({1, f + 1, t0 + f * 100LL, x1, 100.0 + 50.0 * t, 50.0, x1 < 12.0 ? 1 : 2});
    if (f < 30 || f > 32) rows.push_back({2, f + 1, t0 + f * 100LL, 6.0, 80.0 + 52.0 * t, 52.0, 1});
    if (f < 40 || f >= 60) rows.push_back({3, f + 1, t0 + f * 100LL, 30.0, 60.0 + 55.0 * t, 55.0, 3});
  }
  return rows;
}

std::string whitespace_form(const std::vector<Row>& rows) {
  std::ostringstream out;
  for (const auto& r : rows) {
    out << r.id << "  " << r.frame << "  120  " << r.time_ms << "  " << r.x_ft << "  " << r.y_ft
        << "  6042000.1  2133000.2  15.0  6.0  2  " << r.vel_fps << "  0.00  " << r.lane << "  0  0  0.00  0.00\n";
  }
  return out.str();
}

std::string csv_form(const std::vector<Row>& rows) {
  std::ostringstream out;
  out << "Vehicle_ID,Frame_ID,Total_Frames,Global_Time,Local_X,Local_Y,Global_X,Global_Y,v_length,v_Width,v_Class,"
         "v_Vel,v_Acc,Lane_ID,Preceding,Following,Space_Headway,Time_Headway\n";
  for (const auto& r : rows) {
    out << r.id << "," << r.frame << ",120," << r.time_ms << "," << r.x_ft << "," << r.y_ft
        << ",6042000.1,2133000.2,15.0,6.0,2," << r.vel_fps << ",0.00," << r.lane << ",0,0,0.00,0.00\n";
  }
  return out.str();
}

class Ngsim : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("iaplan_test_ngsim_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;

  std::string import_error(const std::string& text) {
    write_file_atomic(dir_ / "bad.txt", text);
    try {
      import_ngsim(dir_ / "bad.txt", dir_ / "bad_out");
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
};

}  // namespace

TEST_F(Ngsim, WhitespaceFormGivesOneLaneChangeEpisode) {
  write_file_atomic(dir_ / "trajectories.txt", whitespace_form(scenario()));
  const auto summary = import_ngsim(dir_ / "trajectories.txt", dir_ / "out");
  EXPECT_EQ(summary.rows, 120 + 117 + 100);
  EXPECT_EQ(summary.vehicles, 4);  // vehicle 3 split at its 2 s hole
  EXPECT_EQ(summary.lane_count, 3);
  EXPECT_NEAR(summary.lane_width_m, 12.0 * kFt, 1e-6);
  EXPECT_EQ(summary.lane_changes, 1);
  EXPECT_EQ(summary.episodes, 1);

  // The same run-directory formats as a SUMO run: Manifest, road.json, episode CSVs.
  const Manifest manifest = Manifest::read(dir_ / "out");
  ASSERT_EQ(manifest.episodes.size(), 1u);
  const EpisodeEntry& ep = manifest.episodes[0];
  EXPECT_EQ(manifest.info.command, "import-ngsim");
  EXPECT_EQ(ep.summary["target_vehicle_id"], 1);
  EXPECT_EQ(ep.summary["ego_vehicle_id"], 2);
  EXPECT_EQ(ep.summary["from_lane_index"], 1);
  EXPECT_EQ(ep.summary["to_lane_index"], 2);  // NGSIM lane 1 (leftmost) is our index 2 (0 = rightmost)
  const std::string csv = read_file(episode_csv_path(dir_ / "out", ep.name));
  EXPECT_EQ(ep.checksum, fnv1a_hex(csv));

  const auto rows = read_episode_csv(episode_csv_path(dir_ / "out", ep.name));
  // Both vehicles over 0 ... 11.9 s (vehicle 2's missing frames interpolated), and vehicle 3, always within
  // 40 ft of the target, as a neighbour wherever it is tracked: its two tracks (40 and 60 steps).
  EXPECT_EQ(rows.size(), 2u * 120u + 100u);
  std::map<Role, int> by_role;
  std::map<std::string, int> by_id;
  for (const auto& r : rows) {
    ++by_role[r.role];
    ++by_id[r.vehicle_id];
  }
  EXPECT_EQ(by_role[Role::kAv], 120);
  EXPECT_EQ(by_role[Role::kHdv], 120);
  EXPECT_EQ(by_role[Role::kBackground], 100);
  EXPECT_EQ(by_id["v3_1"], 40);
  EXPECT_EQ(by_id["v3_2"], 60);
  EXPECT_EQ(summary.neighbour_rows, 100);
  EXPECT_EQ(ep.summary["neighbour_rows"], 100);
  EXPECT_EQ(ep.summary["neighbour_vehicles"], 2);
  EXPECT_EQ(ep.summary["neighbour_range_m"], 60.0);
  // First ego row: t = 0, x = 80 ft, lane 1 centre at 30 ft from the right edge, 52 ft/s, 15 ft long.
  const VehicleRecord& first = rows[0];
  EXPECT_EQ(first.vehicle_id, kEgoId);
  EXPECT_EQ(first.role, Role::kAv);
  EXPECT_DOUBLE_EQ(first.time_s, 0.0);
  EXPECT_NEAR(first.x_m, 80.0 * kFt, 1e-3);
  EXPECT_NEAR(first.y_m, 30.0 * kFt, 1e-3);
  EXPECT_NEAR(first.vx_mps, 52.0 * kFt, 1e-3);
  EXPECT_EQ(first.lane_index, 2);
  EXPECT_NEAR(first.length_m, 15.0 * kFt, 1e-2);

  const RoadGeometry road = RoadGeometry::from_json(read_file(dir_ / "out" / "road.json"), "road.json");
  ASSERT_EQ(road.lanes.size(), 3u);
  EXPECT_NEAR(road.lanes[0].centre_d_m, 6.0 * kFt, 1e-6);
  EXPECT_NEAR(road.lanes[2].centre_d_m, 30.0 * kFt, 1e-6);
  EXPECT_GT(road.lanes[0].speed_limit_mps, 0.0);

  // `iaplan dataset` reads the import like any run: 11.9 s episode, windows t0 = 3.0 ... 6.8 s.
  const DatasetStats stats = build_dataset(dir_ / "out", dir_ / "ds", DatasetOptions{});
  EXPECT_EQ(stats.episodes_used, 1);
  EXPECT_EQ(stats.samples, 20);
}

TEST_F(Ngsim, CsvFormWithHeaderGivesTheSameEpisodes) {
  write_file_atomic(dir_ / "a.txt", whitespace_form(scenario()));
  write_file_atomic(dir_ / "b.csv", csv_form(scenario()));
  import_ngsim(dir_ / "a.txt", dir_ / "a");
  import_ngsim(dir_ / "b.csv", dir_ / "b");
  const auto ma = nlohmann::json::parse(read_file(dir_ / "a" / "manifest.json"));
  const auto mb = nlohmann::json::parse(read_file(dir_ / "b" / "manifest.json"));
  ASSERT_EQ(mb["episodes"].size(), 1u);
  EXPECT_EQ(ma["episodes"][0]["checksum"], mb["episodes"][0]["checksum"]);
  EXPECT_EQ(read_file(dir_ / "a" / "road.json"), read_file(dir_ / "b" / "road.json"));
}

TEST_F(Ngsim, DatasetPoolsSeveralRunsInOrder) {
  write_file_atomic(dir_ / "a.txt", whitespace_form(scenario()));
  import_ngsim(dir_ / "a.txt", dir_ / "a");
  import_ngsim(dir_ / "a.txt", dir_ / "b");
  const DatasetStats one = build_dataset(dir_ / "a", dir_ / "ds1", DatasetOptions{});
  const DatasetStats both =
      build_dataset(std::vector<std::filesystem::path>{dir_ / "a", dir_ / "b"}, dir_ / "ds2", DatasetOptions{});
  EXPECT_EQ(both.episodes_used, 2 * one.episodes_used);
  EXPECT_EQ(both.samples, 2 * one.samples);
  const std::string records = read_file(dir_ / "ds1" / "samples.f32");
  std::string pooled = read_file(dir_ / "ds2" / "samples.f32");
  ASSERT_EQ(pooled.size(), 2 * records.size());
  // The first run's records come first, unchanged.
  EXPECT_EQ(pooled.substr(0, records.size()), records);
  const auto meta = nlohmann::json::parse(read_file(dir_ / "ds2" / "meta.json"));
  ASSERT_EQ(meta["episodes"].size(), 2u);
  EXPECT_EQ(meta["episodes"][0]["name"], "1/" + meta["episodes"][0]["name"].get<std::string>().substr(2));
  EXPECT_EQ(meta["episodes"][1]["name"].get<std::string>().substr(0, 2), "2/");
  EXPECT_EQ(meta["episodes"][1]["first_sample"], one.samples);
  EXPECT_EQ(meta["source_logs"].size(), 2u);
  // One run gives exactly the single-run dataset.
  build_dataset(std::vector<std::filesystem::path>{dir_ / "a"}, dir_ / "ds3", DatasetOptions{});
  EXPECT_EQ(read_file(dir_ / "ds3" / "meta.json"), read_file(dir_ / "ds1" / "meta.json"));
}

TEST_F(Ngsim, NoLaneChangeNoEpisode) {
  std::vector<Row> rows;
  for (const auto& r : scenario()) {
    if (r.id != 1) rows.push_back(r);
  }
  write_file_atomic(dir_ / "keep.txt", whitespace_form(rows));
  const auto summary = import_ngsim(dir_ / "keep.txt", dir_ / "keep");
  EXPECT_EQ(summary.lane_changes, 0);
  EXPECT_EQ(summary.episodes, 0);
  EXPECT_TRUE(nlohmann::json::parse(read_file(dir_ / "keep" / "manifest.json"))["episodes"].empty());
}

TEST_F(Ngsim, MalformedRowsNameTheLine) {
  std::string text = whitespace_form(scenario());
  std::istringstream in(text);
  std::string l1, l2, l3, rest;
  std::getline(in, l1);
  std::getline(in, l2);
  std::getline(in, l3);
  std::string msg = import_error(l1 + "\n" + l2 + "\n1 2 3\n");
  EXPECT_NE(msg.find("bad.txt:3: expected 18 columns, found 3"), std::string::npos) << msg;
  std::string broken = l2;
  broken.replace(broken.find("  80  "), 6, "  8x0  ");
  msg = import_error(l1 + "\n\n" + broken + "\n");
  EXPECT_NE(msg.find("bad.txt:3: column 'Local_Y': value '8x0' is not a number"), std::string::npos) << msg;
  const std::string csv = csv_form(scenario());
  const std::string header = csv.substr(0, csv.find('\n'));
  msg = import_error(header + "\n1,2,3\n");
  EXPECT_NE(msg.find("bad.txt:2: expected 18 columns, found 3"), std::string::npos) << msg;
  msg = import_error("Vehicle_ID,Frame_ID,Global_Time\n1,2,3\n");
  EXPECT_NE(msg.find("bad.txt:1: header lacks the NGSIM column 'Total_Frames'"), std::string::npos) << msg;
  msg = import_error(csv.substr(csv.find('\n') + 1));
  EXPECT_NE(msg.find("needs the header line"), std::string::npos) << msg;
  msg = import_error("\n\n");
  EXPECT_NE(msg.find("no data rows"), std::string::npos) << msg;
}

namespace {

/// Three vehicles for --mode all, 20 s at 10 Hz on a 3-lane road (NGSIM lane 1 leftmost; centres at 6, 18,
/// 30 ft): A (id 1) in lane 2 with B (id 2) 100 ft ahead in the same lane; A moves to lane 1 between 10 and
/// 13 s; C (id 3) drives in lane 1, 60 ft ahead of A.
std::vector<Row> all_mode_scenario() {
  std::vector<Row> rows;
  const long long t0 = 1118846979700;
  for (int f = 0; f < 200; ++f) {
    const double t = f * 0.1;
    const double u = std::clamp((t - 10.0) / 3.0, 0.0, 1.0);
    const double xa = 18.0 - 12.0 * (10 * u * u * u - 15 * u * u * u * u + 6 * u * u * u * u * u);
    rows.push_back({1, f + 1, t0 + f * 100LL, xa, 100.0 + 50.0 * t, 50.0, xa < 12.0 ? 1 : 2});
    rows.push_back({2, f + 1, t0 + f * 100LL, 18.0, 200.0 + 50.0 * t, 50.0, 2});
    rows.push_back({3, f + 1, t0 + f * 100LL, 6.0, 160.0 + 50.0 * t, 50.0, 1});
  }
  return rows;
}

}  // namespace

TEST_F(Ngsim, ModeAllPairsEveryVehicleWithItsMostRelevantNeighbour) {
  write_file_atomic(dir_ / "all.txt", whitespace_form(all_mode_scenario()));
  NgsimImportOptions options;
  options.mode = "all";
  const auto summary = import_ngsim(dir_ / "all.txt", dir_ / "all", options);
  const Manifest manifest = Manifest::read(dir_ / "all");
  std::map<int, std::vector<const EpisodeEntry*>> by_target;
  for (const auto& e : manifest.episodes) by_target[e.summary["target_vehicle_id"].get<int>()].push_back(&e);
  // A: its leader B until it starts moving towards lane 1, then C (the lane it moves to; then its leader).
  ASSERT_EQ(by_target[1].size(), 2u);
  EXPECT_EQ(by_target[1][0]->summary["ego_vehicle_id"], 2);
  EXPECT_EQ(by_target[1][0]->summary["relation"], "leader");
  EXPECT_EQ(by_target[1][1]->summary["ego_vehicle_id"], 3);
  EXPECT_TRUE(by_target[1][1]->summary["relation_steps"].contains("target_lane"));
  EXPECT_TRUE(by_target[1][1]->summary["relation_steps"].contains("leader"));
  // The switch happens once A moves left (the lane change starts at 10 s), not before.
  const double switch_s = by_target[1][1]->summary["segment_start_s"].get<double>() +
                          by_target[1][1]->summary["global_time_start_ms"].get<double>() / 1000.0 - 1118846979.7;
  EXPECT_GT(switch_s, 10.0);
  EXPECT_LT(switch_s, 11.5);
  // B has no leader and no lane change: the nearest vehicle in an adjacent lane, C (40 ft behind), the whole
  // time (A, its follower until A leaves the lane, ranks below an adjacent vehicle).
  ASSERT_EQ(by_target[2].size(), 1u);
  EXPECT_EQ(by_target[2][0]->summary["ego_vehicle_id"], 3);
  EXPECT_EQ(by_target[2][0]->summary["relation"], "adjacent");
  EXPECT_EQ(by_target[2][0]->summary["duration_s"], 19.9);
  // C: no leader; B (40 ft ahead, adjacent) is nearer than A; once A is in C's lane, A is C's follower, and an
  // adjacent vehicle ranks above a follower.
  ASSERT_EQ(by_target[3].size(), 1u);
  EXPECT_EQ(by_target[3][0]->summary["ego_vehicle_id"], 2);
  EXPECT_EQ(by_target[3][0]->summary["group"], "v3");
  EXPECT_EQ(summary.steps_without_neighbour, 0);
  // Windows have their "now" inside the neighbour's run: B's and C's whole 19.9 s give (19.9 − 8) / 0.2 + 1.
  const DatasetStats stats = build_dataset(dir_ / "all", dir_ / "all_ds", DatasetOptions{});
  EXPECT_EQ(stats.episodes_used, 4);
  const auto meta = nlohmann::json::parse(read_file(dir_ / "all_ds" / "meta.json"));
  for (const auto& e : meta["episodes"]) {
    if (e["name"].get<std::string>().rfind("ngsim_v2_", 0) == 0) EXPECT_EQ(e["samples"], 60);
    EXPECT_EQ(e["group"], "v" + e["name"].get<std::string>().substr(7, 1));
  }
}

TEST_F(Ngsim, DatasetWhereKeepsTheEpisodesOfOneRelation) {
  write_file_atomic(dir_ / "all.txt", whitespace_form(all_mode_scenario()));
  NgsimImportOptions options;
  options.mode = "all";
  import_ngsim(dir_ / "all.txt", dir_ / "all", options);
  const DatasetStats every = build_dataset(dir_ / "all", dir_ / "every", DatasetOptions{});
  // Exactly the episodes whose summary says "leader" (A behind B, and A behind C after its lane change).
  std::set<std::string> leaders;
  for (const auto& e : Manifest::read(dir_ / "all").episodes) {
    if (e.summary["relation"] == "leader") leaders.insert(e.name);
  }
  ASSERT_GE(leaders.size(), 1u);
  ASSERT_LT(leaders.size(), static_cast<std::size_t>(every.episodes_used));
  DatasetOptions leader;
  leader.where = {parse_where("relation=leader", "--where")};
  const DatasetStats stats = build_dataset(dir_ / "all", dir_ / "leader", leader);
  EXPECT_EQ(stats.episodes_used, static_cast<int>(leaders.size()));
  EXPECT_EQ(stats.episodes_filtered, every.episodes_used - static_cast<int>(leaders.size()));
  const auto meta = nlohmann::json::parse(read_file(dir_ / "leader" / "meta.json"));
  ASSERT_EQ(meta["episodes"].size(), leaders.size());
  for (const auto& e : meta["episodes"]) EXPECT_EQ(leaders.count(e["name"].get<std::string>()), 1u) << e;
  EXPECT_EQ(meta["where"]["relation"], "leader");
  // Numbers match their JSON text; several conditions must all hold.
  DatasetOptions by_id;
  by_id.where = {{"target_vehicle_id", "3"}, {"relation", "adjacent"}};
  EXPECT_EQ(build_dataset(dir_ / "all", dir_ / "v3", by_id).episodes_used, 1);
  // Nothing matching is an error naming the filter and the manifest; malformed filters name the option.
  DatasetOptions none;
  none.where = {{"relation", "behind"}};
  try {
    build_dataset(dir_ / "all", dir_ / "none", none);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("relation=behind"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("manifest.json"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir_ / "none" / "meta.json"));
  for (const char* bad : {"relation", "=leader", "relation="}) {
    EXPECT_THROW(parse_where(bad, "--where"), InputError) << bad;
  }
}

TEST_F(Ngsim, SplitByVehicleIsSeededRecordedAndTheSameInBothModes) {
  write_file_atomic(dir_ / "all.txt", whitespace_form(all_mode_scenario()));
  NgsimImportOptions options;
  options.mode = "all";
  options.split = parse_split("0.34,0.33,0.33");
  options.split_seed = 4;
  const auto summary = import_ngsim(dir_ / "all.txt", dir_ / "split", options);
  EXPECT_EQ(summary.vehicles_per_part.at("train") + summary.vehicles_per_part.at("validation") +
                summary.vehicles_per_part.at("test"),
            3);
  const auto split = nlohmann::json::parse(read_file(dir_ / "split" / "split.json"));
  EXPECT_EQ(split["seed"], 4);
  EXPECT_EQ(split["mode"], "all");
  for (const char* part : {"train", "validation", "test"}) {
    ASSERT_EQ(split["parts"][part]["vehicles"].size(), 1u) << part;
    const int vehicle = split["parts"][part]["vehicles"][0];
    // Every episode of a part has its target among the part's vehicles; the part is a run directory.
    const Manifest m = Manifest::read(dir_ / "split" / part);
    EXPECT_FALSE(m.episodes.empty()) << part;
    for (const auto& e : m.episodes) EXPECT_EQ(e.summary["target_vehicle_id"], vehicle) << part;
    EXPECT_TRUE(fs::exists(dir_ / "split" / part / "road.json"));
  }
  // The same seed splits the lane-change import identically (the split is over the file's vehicles).
  options.mode = "lane-change";
  import_ngsim(dir_ / "all.txt", dir_ / "split_lc", options);
  const auto split_lc = nlohmann::json::parse(read_file(dir_ / "split_lc" / "split.json"));
  for (const char* part : {"train", "validation", "test"}) {
    EXPECT_EQ(split_lc["parts"][part]["vehicles"], split["parts"][part]["vehicles"]) << part;
  }
  // Another seed, another assignment (for some seed of a few).
  bool differs = false;
  for (std::uint64_t seed = 5; seed < 10 && !differs; ++seed) {
    options.split_seed = seed;
    import_ngsim(dir_ / "all.txt", dir_ / "split_other", options);
    const auto other = nlohmann::json::parse(read_file(dir_ / "split_other" / "split.json"));
    differs = other["parts"]["test"]["vehicles"] != split["parts"]["test"]["vehicles"];
  }
  EXPECT_TRUE(differs);
}

TEST_F(Ngsim, BadSplitsAndModesNameTheOption) {
  for (const char* bad : {"0.7,0.2", "0.7,0.2,0.2", "0,0.5,0.5", "0.5,0.5,0", "a,b,c"}) {
    try {
      parse_split(bad);
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("--split '" + std::string(bad) + "'"), std::string::npos) << e.what();
    }
  }
  write_file_atomic(dir_ / "all.txt", whitespace_form(all_mode_scenario()));
  NgsimImportOptions options;
  options.mode = "every";
  EXPECT_THROW(import_ngsim(dir_ / "all.txt", dir_ / "x", options), InputError);
}

namespace {

/// scenario() (vehicle 1 changes to lane 1 with vehicle 2 there as its ego; vehicle 3 in lane 3, split at its
/// hole) and two more vehicles in lane 3: vehicle 4 always 300 ft (91.4 m) ahead of the target; vehicle 5
/// starts 300 ft ahead at 30 ft/s and falls back by 20 ft/s, so it is within 60 m (196.85 ft) of the target
/// from t = 5.2 s (196 ft; 198 ft = 60.35 m at 5.1 s). Its distance to the ego is 20 + 2t ft larger: 62.7 m at
/// 5.2 s, so the range is measured from the target.
std::vector<Row> neighbour_scenario() {
  std::vector<Row> rows = scenario();
  const long long t0 = 1118846979700;
  for (int f = 0; f < 120; ++f) {
    const double t = f * 0.1;
    rows.push_back({4, f + 1, t0 + f * 100LL, 30.0, 400.0 + 50.0 * t, 50.0, 3});
    rows.push_back({5, f + 1, t0 + f * 100LL, 30.0, 400.0 + 30.0 * t, 30.0, 3});
  }
  return rows;
}

}  // namespace

TEST_F(Ngsim, NeighboursWithinRangeOfTheTargetGetBackgroundRows) {
  write_file_atomic(dir_ / "n.txt", whitespace_form(neighbour_scenario()));
  const auto summary = import_ngsim(dir_ / "n.txt", dir_ / "n");
  const Manifest manifest = Manifest::read(dir_ / "n");
  ASSERT_EQ(manifest.episodes.size(), 1u);
  const EpisodeEntry& ep = manifest.episodes[0];
  EXPECT_EQ(ep.summary["ego_vehicle_id"], 2);
  const auto rows = read_episode_csv(episode_csv_path(dir_ / "n", ep.name));
  // Vehicle 3's two tracks (40 + 60 steps) and vehicle 5 from 5.2 s to 11.9 s (68 steps); never vehicle 4.
  std::map<std::string, int> steps;
  const VehicleRecord* first_v5 = nullptr;
  for (const auto& r : rows) {
    if (r.role != Role::kBackground) continue;
    ++steps[r.vehicle_id];
    if (r.vehicle_id == "v5" && first_v5 == nullptr) first_v5 = &r;
  }
  EXPECT_EQ(steps, (std::map<std::string, int>{{"v3_1", 40}, {"v3_2", 60}, {"v5", 68}}));
  EXPECT_EQ(summary.neighbour_rows, 168);
  EXPECT_EQ(ep.summary["neighbour_rows"], 168);
  EXPECT_EQ(ep.summary["neighbour_vehicles"], 3);
  // Vehicle 5's first row, converted like the ego's and the target's: Local_Y 400 + 30 · 5.2 = 556 ft, lane 3
  // (centre 30 ft from the left edge, 6 ft from the right edge: our lane 0), 30 ft/s.
  ASSERT_NE(first_v5, nullptr);
  EXPECT_NEAR(first_v5->time_s, 5.2, 1e-9);
  EXPECT_NEAR(first_v5->x_m, 556.0 * kFt, 1e-3);
  EXPECT_NEAR(first_v5->y_m, 6.0 * kFt, 1e-3);
  EXPECT_NEAR(first_v5->vx_mps, 30.0 * kFt, 1e-3);
  EXPECT_NEAR(first_v5->heading_rad, 0.0, 1e-9);
  EXPECT_EQ(first_v5->lane_index, 0);
  EXPECT_NEAR(first_v5->length_m, 15.0 * kFt, 1e-2);
  // Per step: ego, target, then the neighbours by track (v3_2 before v5), time never decreasing.
  std::vector<std::string> at_7s;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (i > 0) EXPECT_GE(rows[i].time_s, rows[i - 1].time_s);
    if (std::abs(rows[i].time_s - 7.0) < 1e-6) at_7s.push_back(rows[i].vehicle_id);
  }
  EXPECT_EQ(at_7s, (std::vector<std::string>{kEgoId, kTargetId, "v3_2", "v5"}));
  // The dataset builder reads the log as before (its windows come from the ego and the target).
  EXPECT_EQ(build_dataset(dir_ / "n", dir_ / "ds", DatasetOptions{}).samples, 20);
}

TEST_F(Ngsim, ZeroNeighbourRangeWritesTheTwoVehicleImportByteForByte) {
  // The checksums are those of the import before neighbour rows existed (commit 63d3cc3), for this input.
  write_file_atomic(dir_ / "n.txt", whitespace_form(neighbour_scenario()));
  NgsimImportOptions options;
  options.neighbour_range_m = 0.0;
  const auto summary = import_ngsim(dir_ / "n.txt", dir_ / "n", options);
  EXPECT_EQ(summary.neighbour_rows, 0);
  const Manifest manifest = Manifest::read(dir_ / "n");
  ASSERT_EQ(manifest.episodes.size(), 1u);
  EXPECT_EQ(manifest.episodes[0].checksum, "0c9888a82e797dd7");
  EXPECT_FALSE(manifest.episodes[0].summary.contains("neighbour_range_m"));
  EXPECT_EQ(fnv1a_hex(read_file(dir_ / "n" / "manifest.json")), "385cfabf54ef2d5d");
  for (const auto& r : read_episode_csv(episode_csv_path(dir_ / "n", manifest.episodes[0].name))) {
    EXPECT_NE(r.role, Role::kBackground);
  }
  // The same in --mode all (every episode's checksum is in the manifest).
  write_file_atomic(dir_ / "a.txt", whitespace_form(all_mode_scenario()));
  options.mode = "all";
  import_ngsim(dir_ / "a.txt", dir_ / "a", options);
  EXPECT_EQ(fnv1a_hex(read_file(dir_ / "a" / "manifest.json")), "c5f51c791a05fa88");
  // With a range, the ego and target rows are those of the two-vehicle log, in the same order.
  options.neighbour_range_m = 60.0;
  import_ngsim(dir_ / "a.txt", dir_ / "a60", options);
  const Manifest two = Manifest::read(dir_ / "a");
  const Manifest all = Manifest::read(dir_ / "a60");
  ASSERT_EQ(all.episodes.size(), two.episodes.size());
  for (std::size_t i = 0; i < all.episodes.size(); ++i) {
    std::vector<VehicleRecord> pair;
    for (auto& r : read_episode_csv(episode_csv_path(dir_ / "a60", all.episodes[i].name))) {
      if (r.role != Role::kBackground) pair.push_back(std::move(r));
    }
    EXPECT_EQ(fnv1a_hex(episode_csv(pair)), two.episodes[i].checksum) << all.episodes[i].name;
    // Three vehicles, so each episode's third vehicle is its only neighbour (all within 60 m).
    EXPECT_EQ(all.episodes[i].summary["neighbour_vehicles"], 1) << all.episodes[i].name;
  }
}

TEST_F(Ngsim, NeighbourRangeMustBeAFiniteDistance) {
  write_file_atomic(dir_ / "n.txt", whitespace_form(scenario()));
  for (double bad : {-1.0, std::nan(""), HUGE_VAL}) {
    NgsimImportOptions options;
    options.neighbour_range_m = bad;
    try {
      import_ngsim(dir_ / "n.txt", dir_ / "bad", options);
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("--neighbour-range"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("is not a distance >= 0 m"), std::string::npos) << e.what();
    }
  }
  EXPECT_FALSE(fs::exists(dir_ / "bad"));
}

TEST(NgsimText, OutOfRangeAndNonFiniteValuesNameLineColumnAndValue) {
  const std::string header =
      "Vehicle_ID,Frame_ID,Total_Frames,Global_Time,Local_X,Local_Y,Global_X,Global_Y,v_length,v_Width,v_Class,"
      "v_Vel,v_Acc,Lane_ID,Preceding,Following,Space_Headway,Time_Headway\n";
  // Columns: id, frame, total, time, x, y, gx, gy, length, width, class, vel, acc, lane, ...
  const auto line = [](const std::string& id, const std::string& time, const std::string& x, const std::string& vel,
                       const std::string& lane) {
    return id + ",1,120," + time + "," + x + ",100,0,0,15,6,2," + vel + ",0," + lane + ",0,0,0,0\n";
  };
  const std::string good = line("1", "1118846979700", "6", "50", "1");
  EXPECT_EQ(parse_ngsim(header + good, "us101.csv").size(), 1u);
  struct Case {
    std::string row;
    std::string message;
  };
  const std::vector<Case> cases = {
      {line("1e300", "1118846979700", "6", "50", "1"),
       "us101.csv:3: column 'Vehicle_ID': value '1e300' is not a vehicle id in [0, 1e9]"},
      {line("2.5", "1118846979700", "6", "50", "1"),
       "us101.csv:3: column 'Vehicle_ID': value '2.5' is not a vehicle id in [0, 1e9]"},
      {line("1", "-5", "6", "50", "1"), "us101.csv:3: column 'Global_Time': value '-5' is not a time in [0, 1e15] ms"},
      {line("1", "9e18", "6", "50", "1"),
       "us101.csv:3: column 'Global_Time': value '9e18' is not a time in [0, 1e15] ms"},
      {line("1", "1118846979700", "nan", "50", "1"), "us101.csv:3: column 'Local_X': value 'nan' is not a number"},
      {line("1", "1118846979700", "1e9", "50", "1"),
       "us101.csv:3: column 'Local_X': value '1e9' is not a lateral position in [-1e6, 1e6] ft"},
      {line("1", "1118846979700", "6", "inf", "1"), "us101.csv:3: column 'v_Vel': value 'inf' is not a number"},
      {line("1", "1118846979700", "6", "50", "0"), "us101.csv:3: column 'Lane_ID': value '0' is not a lane number"},
      {line("1", "1118846979700", "6", "50", "1e10"),
       "us101.csv:3: column 'Lane_ID': value '1e10' is not a lane number in [1, 100]"},
  };
  for (const auto& c : cases) {
    try {
      parse_ngsim(header + good + c.row, "us101.csv");
      ADD_FAILURE() << "accepted: " << c.row;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << e.what();
    }
  }
}

TEST(NgsimText, LaneCentresTooCloseForARoadAreRejected) {
  // Two Lane_IDs whose vehicles drive 0.2 ft apart: no road with 0.06 m lanes (road.json would be rejected).
  std::ostringstream text;
  for (int f = 0; f < 20; ++f) {
    text << "1 " << f + 1 << " 20 " << 1118846979700 + 100LL * f << " 6.0 " << 100 + 5 * f
         << " 0 0 15 6 2 50 0 1 0 0 0 0\n";
    text << "2 " << f + 1 << " 20 " << 1118846979700 + 100LL * f << " 6.2 " << 80 + 5 * f
         << " 0 0 15 6 2 50 0 2 0 0 0 0\n";
  }
  try {
    convert_ngsim(parse_ngsim(text.str(), "close.txt"), "close.txt", "close.txt", "0");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("close.txt: the lane centres (median Local_X of each of 2 Lane_IDs) give a "
                                         "lane width of 0.061 m, expected 1 to 20 m"),
              std::string::npos)
        << e.what();
  }
}
