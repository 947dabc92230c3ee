// The other files of a run directory: manifest.json and road.json parsed from text with errors that name the
// key, and the dataset builder's window loop on hostile logs (time stamps far apart, duplicate rows).
#include "iaplan/common/error.hpp"
#include "iaplan/common/road.hpp"
#include "iaplan/data/dataset.hpp"
#include "iaplan/data/record.hpp"
#include "iaplan/data/run_output.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>

using namespace iaplan;
using namespace iaplan::data;

namespace {

nlohmann::json good_manifest() {
  return nlohmann::json::parse(R"({"format": "iaplan-run", "version": 1, "command": "generate",
    "config_hash": "abc", "scenario": "s.sumocfg", "mode": "hdv_hdv", "sumo_version": "1.15.0", "seed": 7,
    "episodes_requested": 2, "episodes": [
      {"index": 0, "name": "ep000000", "status": "ok", "checksum": "00", "summary": {}},
      {"index": 1, "name": "ep000001", "status": "failed", "reason": "x", "checksum": "01"}]})");
}

std::string manifest_error(const nlohmann::json& j) {
  try {
    Manifest::parse(j.dump(), "run/manifest.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string road_error(const std::string& text) {
  try {
    RoadGeometry::from_json(text, "run/road.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

VehicleRecord row(double t, const char* id, Role role, double x) {
  VehicleRecord r;
  r.time_s = t;
  r.vehicle_id = id;
  r.role = role;
  r.x_m = x;
  r.y_m = 1.75;
  r.vx_mps = 20.0;
  return r;
}

RoadGeometry straight_road() {
  RoadGeometry road;
  road.reference = ReferenceLine({{0, 0}, {1000, 0}});
  road.lanes = {{0, 3.5, 1.75, 30.0}, {1, 3.5, 5.25, 30.0}};
  return road;
}

}  // namespace

TEST(ManifestText, GoodManifestParses) {
  const Manifest m = Manifest::parse(good_manifest().dump(), "m.json");
  ASSERT_EQ(m.episodes.size(), 2u);
  EXPECT_EQ(m.info.seed, 7u);
  EXPECT_EQ(m.episodes[1].status, "failed");
  EXPECT_EQ(m.episodes[1].reason, "x");
}

TEST(ManifestText, EveryBadFieldIsNamed) {
  struct Case {
    const char* pointer;  // JSON pointer of the field to replace
    nlohmann::json value;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"/seed", -3, "run/manifest.json: key 'seed': expected an integer >= 0, found -3"},
      {"/episodes_requested", 2.5, "run/manifest.json: key 'episodes_requested': expected an integer in [0, "},
      {"/episodes/1/index", 1e300, "run/manifest.json: episodes[1]: key 'index': expected an integer in [0, "},
      {"/episodes/0/name", "../../etc/passwd", "episodes[0]: key 'name': '../../etc/passwd' is not an episode name"},
      {"/episodes/0/name", "a/b", "'a/b' is not an episode name"},
      {"/episodes/0/status", "maybe", "episodes[0]: key 'status': expected \"ok\" or \"failed\", found \"maybe\""},
      {"/episodes/0/summary", 3, "episodes[0]: summary: expected a JSON object, found 3"},
      {"/episodes", "none", "run/manifest.json: key 'episodes': expected an array, found \"none\""},
      {"/format", "iaplan-dataset", "not an iaplan run manifest (format 'iaplan-dataset', expected 'iaplan-run')"},
      {"/mode", nullptr, "run/manifest.json: key 'mode': expected a string, found null"},
  };
  for (const auto& c : cases) {
    nlohmann::json j = good_manifest();
    j[nlohmann::json::json_pointer(c.pointer)] = c.value;
    const std::string msg = manifest_error(j);
    EXPECT_NE(msg.find(c.message), std::string::npos) << c.pointer << "\n" << msg;
  }
  nlohmann::json j = good_manifest();
  j["shard"] = {{"index", 4}, {"count", 3}};
  EXPECT_NE(manifest_error(j).find("run/manifest.json: shard: key 'index': expected an integer in [1, 3], found 4"),
            std::string::npos)
      << manifest_error(j);
  j = good_manifest();
  j.erase("config_hash");
  EXPECT_NE(manifest_error(j).find("run/manifest.json: key 'config_hash' is missing"), std::string::npos);
  EXPECT_NE(manifest_error(nlohmann::json::array()).find("expected a JSON object, found []"), std::string::npos);
  try {
    Manifest::parse("{\"format\": \"iaplan-run\", ", "run/manifest.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("run/manifest.json: not valid JSON"), std::string::npos) << e.what();
  }
}

TEST(RoadText, BadGeometryIsNamed) {
  const std::string lanes = R"("lanes": [{"index": 0, "width_m": 3.5, "centre_d_m": 1.75, "speed_limit_mps": 30}])";
  EXPECT_EQ(road_error(R"({"reference_line": [[0, 0], [100, 0]], )" + lanes + "}"), "");
  EXPECT_NE(road_error(R"({"reference_line": [[0, 0], [100]], )" + lanes + "}")
                .find("run/road.json: reference_line[1]: expected an [x, y] pair, found [100]"),
            std::string::npos);
  EXPECT_NE(road_error(R"({"reference_line": [[0, 0], [1e300, 0]], )" + lanes + "}")
                .find("reference_line[1]: coordinates must lie in [-1e7, 1e7] m"),
            std::string::npos);
  EXPECT_NE(road_error(R"({"reference_line": [[0, 0], [0, 0]], )" + lanes + "}")
                .find("run/road.json: 'reference_line': reference line: need at least two distinct points"),
            std::string::npos);
  EXPECT_NE(road_error(R"({"reference_line": [[0, 0], ["a", 0]], )" + lanes + "}")
                .find("reference_line[1][0]: expected a finite number, found \"a\""),
            std::string::npos);
  const std::string line = R"({"reference_line": [[0, 0], [100, 0]], "lanes": )";
  EXPECT_NE(road_error(line + R"([{"index": 1, "width_m": 3.5, "centre_d_m": 1.75, "speed_limit_mps": 30}]})")
                .find("run/road.json: lanes[0]: key 'index': expected an integer in [0, 0], found 1"),
            std::string::npos);
  EXPECT_NE(road_error(line + R"([{"index": 0, "width_m": -3.5, "centre_d_m": 1.75, "speed_limit_mps": 30}]})")
                .find("lanes[0]: key 'width_m': expected a number in [0.1, 100], found -3.5"),
            std::string::npos);
  EXPECT_NE(road_error(line + "[]}").find("run/road.json: 'lanes' is empty"), std::string::npos);
}

TEST(DatasetWindows, WorkIsBoundedByRowsNotByTimeSpan) {
  // Two rows per vehicle 10^6 s apart: 10^7 candidate steps if the loop walked the time span.
  const std::vector<VehicleRecord> rows = {row(0.0, "ego", Role::kAv, 10), row(0.0, "target", Role::kHdv, 0),
                                           row(1e6, "ego", Role::kAv, 20), row(1e6, "target", Role::kHdv, 10)};
  std::vector<float> records;
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(append_episode_windows(rows, straight_road(), DatasetOptions{}, 0, "ep.csv", records), 0);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 1.0);
  EXPECT_TRUE(records.empty());
}

TEST(DatasetWindows, CompleteTracksGiveTheSameWindowsAsBefore) {
  // 0 ... 10 s at 0.1 s: windows need 3 s of history and 5 s of future, every 0.2 s: t0 = 3.0 ... 5.0 s.
  std::vector<VehicleRecord> rows;
  for (int k = 0; k <= 100; ++k) {
    rows.push_back(row(0.1 * k, "ego", Role::kAv, 2.0 * k));
    rows.push_back(row(0.1 * k, "target", Role::kHdv, 2.0 * k - 5.0));
  }
  std::vector<float> records;
  EXPECT_EQ(append_episode_windows(rows, straight_road(), DatasetOptions{}, 3, "ep.csv", records), 11);
  ASSERT_EQ(records.size(), 11u * layout::kRecordFloats);
  EXPECT_FLOAT_EQ(records[layout::kMeta], 3.0f);      // ordinal
  EXPECT_FLOAT_EQ(records[layout::kMeta + 1], 3.0f);  // first window at 3.0 s
  EXPECT_FLOAT_EQ(records[10 * layout::kRecordFloats + layout::kMeta + 1], 5.0f);
}

TEST(DatasetWindows, DuplicateRowsAndMissingVehiclesAreNamed) {
  std::vector<float> records;
  const std::vector<VehicleRecord> twice = {row(0.1, "ego", Role::kAv, 0), row(0.1, "target", Role::kHdv, 0),
                                            row(0.1, "ego", Role::kAv, 1)};
  try {
    append_episode_windows(twice, straight_road(), DatasetOptions{}, 0, "run/episodes/ep000003.csv", records);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("run/episodes/ep000003.csv: vehicle 'ego' has two rows at time_s 0.10"),
              std::string::npos)
        << e.what();
  }
  const std::vector<VehicleRecord> alone = {row(0.1, "a", Role::kHdv, 0), row(0.1, "b", Role::kHdv, 3)};
  try {
    append_episode_windows(alone, straight_road(), DatasetOptions{}, 0, "run/episodes/ep000004.csv", records);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("ep000004.csv: cannot tell the ego and target vehicles apart"),
              std::string::npos)
        << e.what();
  }
}

// Known answer: the window's neighbour slots hold the target's leader in its lane first, then the vehicle in
// the lane to its left, then the rest by distance; vehicles beyond 60 m and the ego are not neighbours; a
// vehicle that enters the log late has its early steps invalid.
TEST(DatasetWindows, NeighboursAreTheTargetsLeaderThenTheAdjacentLaneThenByDistance) {
  std::vector<VehicleRecord> rows;
  for (int k = 0; k <= 100; ++k) {
    const double t = 0.1 * k;
    rows.push_back(row(t, "ego", Role::kAv, 2.0 * k));
    rows.push_back(row(t, "target", Role::kHdv, 2.0 * k - 5.0));
    rows.push_back(row(t, "far", Role::kBackground, 2.0 * k + 70.0));              // 75 m ahead of the target
    rows.push_back(row(t, "behind", Role::kBackground, 2.0 * k - 13.0));           // 8 m behind, own lane
    rows.push_back(row(t, "leader", Role::kBackground, 2.0 * k + 25.0));           // 30 m ahead, own lane
    VehicleRecord left = row(t, "left", Role::kBackground, 2.0 * k - 5.0 + 40.0);  // 40 m ahead, lane 1
    left.y_m = 5.25;
    rows.push_back(left);
    if (t >= 2.5) rows.push_back(row(t, "late", Role::kBackground, 2.0 * k - 5.0 + 3.0));  // alongside, from 2.5 s
  }
  std::vector<float> records;
  ASSERT_EQ(append_episode_windows(rows, straight_road(), DatasetOptions{}, 0, "ep.csv", records), 11);
  const float* r = records.data();  // t0 = 3.0 s: ego at s = 60, the frame's origin
  const auto s_now = [&](int slot) { return r[layout::kNeighbourHistory + (slot * kHistoryPoints + 15) * 4]; };
  const auto valid = [&](int slot, int step) { return r[layout::kNeighbourValid + slot * kHistoryPoints + step]; };
  // Own lane: "late" is level with the target (3 m ahead, the nearest leader), then the follower "behind";
  // lane 1: "left"; the rest by distance: "leader" (30 m). "far" is out of range.
  EXPECT_FLOAT_EQ(s_now(0), 55.0f + 3.0f - 60.0f);   // late
  EXPECT_FLOAT_EQ(s_now(1), 60.0f - 13.0f - 60.0f);  // behind
  EXPECT_FLOAT_EQ(s_now(2), 55.0f + 40.0f - 60.0f);  // left
  EXPECT_FLOAT_EQ(s_now(3), 60.0f + 25.0f - 60.0f);  // leader
  EXPECT_EQ(valid(4, 15), 0.0f);                     // "far" and the ego are not neighbours
  // "late" was logged from 2.5 s: the window's steps at 0.0 … 2.4 s are invalid, 2.6 … 3.0 s valid.
  EXPECT_EQ(valid(0, 0), 0.0f);
  EXPECT_EQ(valid(0, 12), 0.0f);
  EXPECT_EQ(valid(0, 13), 1.0f);
  EXPECT_EQ(valid(1, 0), 1.0f);
  EXPECT_FLOAT_EQ(r[layout::kNeighbourHistory + (1 * kHistoryPoints + 15) * 4 + 2], 20.0f);  // vs
}
