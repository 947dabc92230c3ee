#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/common/road.hpp"
#include "iaplan/data/episode_csv.hpp"

#include <nlohmann/json.hpp>
#include <gtest/gtest.h>

#include <filesystem>
#include <vector>

using namespace iaplan;

namespace {

std::filesystem::path scratch(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("iaplan_data_" + name + "_" + std::to_string(::getpid()));
}

std::string error_for(const std::string& csv) {
  const auto path = scratch("bad.csv");
  write_file_atomic(path, csv);
  try {
    data::read_episode_csv(path);
  } catch (const InputError& e) {
    std::filesystem::remove(path);
    return e.what();
  }
  std::filesystem::remove(path);
  return "";
}

std::string parse_error(const std::string& text) {
  try {
    data::parse_episode_csv(text, "run/episodes/ep000007.csv");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(EpisodeCsv, RoundTripKeepsEveryColumn) {
  VehicleRecord a;
  a.time_s = 1.2;
  a.vehicle_id = "ego";
  a.role = Role::kAv;
  a.x_m = 10.1234;
  a.y_m = -5.25;
  a.vx_mps = 27.5;
  a.vy_mps = 0.1234;
  a.ax_mps2 = -1.5;
  a.heading_rad = 0.012345;
  a.yaw_rate_radps = -0.004;
  a.lane_index = 2;
  a.length_m = 4.5;
  a.width_m = 1.8;
  a.selected_candidate = 3;
  a.feasible_candidates = 17;
  a.mpc_status = "solved";
  a.mpc_iterations = 7;
  VehicleRecord b = a;
  b.vehicle_id = "bg0";
  b.role = Role::kBackground;
  const std::string text = data::episode_csv({a, b});
  const auto path = scratch("rt.csv");
  write_file_atomic(path, text);
  const auto rows = data::read_episode_csv(path);
  std::filesystem::remove(path);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].vehicle_id, "ego");
  EXPECT_EQ(rows[0].role, Role::kAv);
  EXPECT_DOUBLE_EQ(rows[0].x_m, 10.1234);
  EXPECT_EQ(rows[0].lane_index, 2);
  EXPECT_EQ(rows[0].mpc_status, "solved");
  EXPECT_EQ(rows[0].feasible_candidates, 17);
  EXPECT_EQ(rows[0].mpc_iterations, 7);
  EXPECT_EQ(rows[1].role, Role::kBackground);
  EXPECT_EQ(data::episode_csv(rows), text);  // same records, same bytes
}

namespace {
// The 17 columns of a log written before the closed-loop columns, with the wall-clock column solve_time_s
// that later logs no longer have (still read, the old column ignored).
std::string planner_header() {
  const std::string full = data::episode_csv_header();
  std::string h = full.substr(0, full.find(",candidates")) + "\n";
  return h.replace(h.find("mpc_iterations"), std::string("mpc_iterations").size(), "solve_time_s");
}
}  // namespace

TEST(EpisodeCsv, MalformedFilesNameLineAndColumn) {
  const std::string header = planner_header();
  const std::string good = "0.1,ego,AV,1,2,3,4,5,6,7,1,4.5,1.8,-1,-1,,0\n";
  EXPECT_NE(error_for("").find("empty file"), std::string::npos);
  std::string msg = error_for("time,id\n");
  EXPECT_NE(msg.find(":1: column 1 'time' is not an episode-log column"), std::string::npos) << msg;
  const std::string bad_number = header + good + "0.2,ego,AV,1,abc,3,4,5,6,7,1,4.5,1.8,-1,-1,,0\n";
  msg = error_for(bad_number);
  EXPECT_NE(msg.find(":3: column 'y_m': 'abc' is not a number"), std::string::npos) << msg;
  EXPECT_NE(
      error_for(header + "0.1,ego,CAR,1,2,3,4,5,6,7,1,4.5,1.8,-1,-1,,0\n").find("'CAR' is not one of AV, HDV, BG"),
      std::string::npos);
  EXPECT_NE(error_for(header + "0.1,ego,AV,1\n").find(":2: expected 17 columns as in the header, found 4"),
            std::string::npos);
}

TEST(EpisodeCsv, NonFiniteAndOutOfRangeValuesAreNamed) {
  const std::string header = planner_header();
  const std::string good = "0.1,ego,AV,1,2,3,4,5,6,7,1,4.5,1.8,-1,-1,,0\n";
  EXPECT_EQ(parse_error(header + good), "");
  struct Case {
    std::string row;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"0.2,ego,AV,nan,2,3,4,5,6,7,1,4.5,1.8,-1,-1,,0", ":3: column 'x_m': 'nan' is not a finite number"},
      {"0.2,ego,AV,1,2,inf,4,5,6,7,1,4.5,1.8,-1,-1,,0", ":3: column 'vx_mps': 'inf' is not a finite number"},
      {"0.2,ego,AV,1,2,3,4,5,6,7,1.5,4.5,1.8,-1,-1,,0",
       ":3: column 'lane_index': '1.5' is not an integer in [-1, 1000000]"},
      {"0.2,ego,AV,1,2,3,4,5,6,7,1e300,4.5,1.8,-1,-1,,0",
       ":3: column 'lane_index': '1e300' is not an integer in [-1, 1000000]"},
      {"0.2,ego,AV,1,2,3,4,5,6,7,1,4.5,1.8,99999999999,-1,,0",
       ":3: column 'selected_candidate': '99999999999' is not an integer in [-1, 1000000]"},
      {"-0.2,ego,AV,1,2,3,4,5,6,7,1,4.5,1.8,-1,-1,,0", ":3: column 'time_s': '-0.2' is not a time in [0, 1e6] s"},
      {"1e300,ego,AV,1,2,3,4,5,6,7,1,4.5,1.8,-1,-1,,0", ":3: column 'time_s': '1e300' is not a time in [0, 1e6] s"},
      {"0.2,,AV,1,2,3,4,5,6,7,1,4.5,1.8,-1,-1,,0", ":3: column 'vehicle_id': empty vehicle id"},
      {"0.2,ego,AV,1,2,3,4,5,6,7,1,4.5,1.8,-1,-1,,0,7", ":3: expected 17 columns as in the header, found 18"},
      {"0.2,ego,AV,1,2,3,4,5,6", ":3: expected 17 columns as in the header, found 9 (truncated line?)"},
  };
  for (const auto& c : cases) {
    const std::string msg = parse_error(header + good + c.row + "\n");
    EXPECT_NE(msg.find("run/episodes/ep000007.csv" + c.message), std::string::npos) << c.row << "\n" << msg;
  }
  // The legacy wall-clock column is not read at all, whatever it holds.
  EXPECT_EQ(parse_error(header + "0.2,ego,AV,1,2,3,4,5,6,7,1,4.5,1.8,-1,-1,,-NaN\n"), "");
}

TEST(EpisodeCsv, ClosedLoopColumnsReadEmptyAsNotApplicable) {
  const std::string header = data::episode_csv_header() + "\n";
  const std::string base = "0.1,ego,AV,1,2,3,4,5,6,7,1,4.5,1.8,3,12,solved,4,";
  EXPECT_EQ(parse_error(header + base + "20,,1,0,2,0,braking,,0\n"), "");
  std::string msg = parse_error(header + base + "20,nan,1,0,2,0,ok,0.1,0\n");
  EXPECT_NE(msg.find(":2: column 'closeness': 'nan' is not a finite number"), std::string::npos) << msg;
  msg = parse_error(header + base + "20,0.5,1,0,2,0,ok,0.1,1.5\n");
  EXPECT_NE(msg.find(":2: column 'prediction_fallbacks': '1.5' is not an integer"), std::string::npos) << msg;
}

// Columns are found by name: any order, the vehicle columns required, each name known and given once.
TEST(EpisodeCsv, ColumnsAreAddressedByName) {
  const std::string full = data::episode_csv_header();
  const std::string required = full.substr(0, full.find(",selected_candidate"));
  EXPECT_EQ(parse_error(required + "\n0.1,ego,AV,1,2,3,4,5,6,7,1,4.5,1.8\n"), "");
  // The same record with its columns in another order reads the same.
  std::vector<VehicleRecord> a = data::parse_episode_csv(required + "\n0.1,ego,AV,1,2,3,4,5,6,7,1,4.5,1.8\n", "a");
  std::vector<VehicleRecord> b = data::parse_episode_csv(
      "y_m,x_m,vx_mps,vy_mps,ax_mps2,heading_rad,yaw_rate_radps,lane_index,length_m,width_m,time_s,vehicle_id,role\n"
      "2,1,3,4,5,6,7,1,4.5,1.8,0.1,ego,AV\n",
      "b");
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(data::episode_csv(a), data::episode_csv(b));
  std::string msg = parse_error(required + ",extra\n");
  EXPECT_NE(msg.find("ep000007.csv:1: column 14 'extra' is not an episode-log column"), std::string::npos) << msg;
  msg = parse_error(required + ",x_m\n");
  EXPECT_NE(msg.find("ep000007.csv:1: column 'x_m' appears twice"), std::string::npos) << msg;
  msg = parse_error(full.substr(full.find(",vehicle_id") + 1) + "\n");
  EXPECT_NE(msg.find("ep000007.csv:1: missing column 'time_s'"), std::string::npos) << msg;
  // A 17-cell row under a 13-column header is as wrong as a short one.
  msg = parse_error(required + "\n0.1,ego,AV,1,2,3,4,5,6,7,1,4.5,1.8,-1,-1,,0\n");
  EXPECT_NE(msg.find(":2: expected 13 columns as in the header, found 17"), std::string::npos) << msg;
}

TEST(RoadJson, RoundTripAndErrors) {
  RoadGeometry road;
  road.reference = ReferenceLine({{0, 0}, {100, 0}, {200, 10}});
  road.lanes = {{0, 3.5, 1.75, 30.0}, {1, 3.5, 5.25, 30.0}};
  const RoadGeometry back = RoadGeometry::from_json(road.to_json(), "road.json");
  ASSERT_EQ(back.lanes.size(), 2u);
  EXPECT_DOUBLE_EQ(back.lanes[1].centre_d_m, 5.25);
  EXPECT_DOUBLE_EQ(back.reference.length_m(), road.reference.length_m());
  EXPECT_EQ(back.lane_at(4.0), 1);
  EXPECT_EQ(back.lane_at(7.5), -1);
  try {
    RoadGeometry::from_json("{\"lanes\": []}", "x/road.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("x/road.json"), std::string::npos);
  }
}

TEST(RoadJson, SectionsChangeTheLanesAlongTheRoad) {
  // 2 lanes, then a lane added on the right from s = 100 m (indices shift, offsets stay), then 2 again.
  RoadGeometry road;
  road.reference = ReferenceLine({{0, 0}, {300, 0}});
  road.lanes = {{0, 3.5, 1.75, 30.0}, {1, 3.5, 5.25, 30.0}};
  road.sections = {{100.0, {{0, 3.5, -1.75, 25.0}, {1, 3.5, 1.75, 30.0}, {2, 3.5, 5.25, 30.0}}},
                   {200.0, {{0, 3.5, 1.75, 30.0}, {1, 3.5, 5.25, 30.0}}}};
  EXPECT_EQ(road.lanes_at(99.9).size(), 2u);
  EXPECT_EQ(road.lanes_at(100.0).size(), 3u);
  EXPECT_EQ(road.lanes_at(250.0).size(), 2u);
  EXPECT_EQ(road.lane_at(50.0, 2.0), 0);
  EXPECT_EQ(road.lane_at(150.0, 2.0), 1);   // the same lane, one index higher beside the added lane
  EXPECT_EQ(road.lane_at(150.0, -1.0), 0);  // the added lane
  EXPECT_EQ(road.lane_at(50.0, -1.0), -1);  // the added lane does not exist yet
  EXPECT_EQ(road.nearest_lane(50.0, -1.0), 0);
  EXPECT_DOUBLE_EQ(road.right_edge_d_m(150.0), -3.5);
  EXPECT_DOUBLE_EQ(road.right_edge_d_m(50.0), 0.0);
  EXPECT_DOUBLE_EQ(road.lane(150.0, 0).speed_limit_mps, 25.0);
  EXPECT_DOUBLE_EQ(road.lane(150.0, 7).centre_d_m, 5.25);  // clamped to the lanes there
  const RoadSample at = road.sample(150.0, 0);
  EXPECT_DOUBLE_EQ(at.right_d_m, -3.5);
  EXPECT_DOUBLE_EQ(at.centre_d_m, -1.75);

  const RoadGeometry back = RoadGeometry::from_json(road.to_json(), "road.json");
  ASSERT_EQ(back.sections.size(), 2u);
  EXPECT_DOUBLE_EQ(back.sections[0].s_begin_m, 100.0);
  EXPECT_EQ(back.lane_at(150.0, 2.0), 1);
  EXPECT_EQ(back.to_json(), road.to_json());

  std::string text = road.to_json();
  text.replace(text.find("\"s_begin_m\": 200"), 18, "\"s_begin_m\": 50.0");
  try {
    RoadGeometry::from_json(text, "x/road.json");
    FAIL() << "sections out of order were accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("x/road.json: sections[1].s_begin_m: expected sections at increasing"),
              std::string::npos)
        << e.what();
  }
}

TEST(RoadJson, ADroppedLaneTapersAwayAcrossTheJunction) {
  // Lanes 0 and 1 until the junction at s = 96 m; from 104 m only the former lane 1. Across the taper the lane
  // layout (and so the predictor's road features) is still the first one, but the drivable right edge rises
  // linearly from 0 to 3.5 m: a car at the lane's centre (d 1.75) leaves the road halfway along it.
  RoadGeometry road;
  road.reference = ReferenceLine({{0, 0}, {300, 0}});
  road.lanes = {{0, 3.5, 1.75, 30.0}, {1, 3.5, 5.25, 30.0}};
  road.sections = {{104.0, {{0, 3.5, 5.25, 30.0}}, 8.0}};
  EXPECT_DOUBLE_EQ(road.drivable_right_edge_d_m(95.0), 0.0);
  EXPECT_DOUBLE_EQ(road.drivable_right_edge_d_m(96.0), 0.0);
  EXPECT_DOUBLE_EQ(road.drivable_right_edge_d_m(100.0), 1.75);
  EXPECT_DOUBLE_EQ(road.drivable_right_edge_d_m(104.0), 3.5);
  EXPECT_DOUBLE_EQ(road.drivable_left_edge_d_m(100.0), 7.0);
  EXPECT_DOUBLE_EQ(road.right_edge_d_m(100.0), 0.0);  // the lanes' edge: the layout before the section
  EXPECT_EQ(road.lane_at(100.0, 1.0), 0);
  EXPECT_TRUE(road.on_road(99.0, 1.75));
  EXPECT_FALSE(road.on_road(101.0, 1.75));
  EXPECT_FALSE(road.on_road(101.0, 1.0));
  EXPECT_TRUE(road.on_road(101.0, 3.0));
  EXPECT_FALSE(road.on_road(105.0, 3.0));
  EXPECT_TRUE(road.on_road(105.0, 4.0));

  const RoadGeometry back = RoadGeometry::from_json(road.to_json(), "road.json");
  ASSERT_EQ(back.sections.size(), 1u);
  EXPECT_DOUBLE_EQ(back.sections[0].taper_m, 8.0);
  EXPECT_EQ(back.to_json(), road.to_json());
  // A file without tapers (written before them) reads as steps.
  std::string text = road.to_json();
  const std::string key = "\"taper_m\": 8.0";
  ASSERT_NE(text.find(key), std::string::npos) << text;
  nlohmann::json without = nlohmann::json::parse(text);
  without["sections"][0].erase("taper_m");
  const std::string old = without.dump(1);
  RoadGeometry stepped;
  ASSERT_NO_THROW(stepped = RoadGeometry::from_json(old, "old/road.json")) << old;
  EXPECT_DOUBLE_EQ(stepped.sections[0].taper_m, 0.0);
  EXPECT_TRUE(stepped.on_road(103.0, 1.75));
  // A taper longer than the stretch before its section is refused, naming the key.
  std::string bad = text;
  bad.replace(bad.find(key), key.size(), "\"taper_m\": 150.0");
  try {
    RoadGeometry::from_json(bad, "x/road.json");
    FAIL() << "a taper reaching before the road's start was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("x/road.json: sections[0]"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("taper_m"), std::string::npos) << e.what();
  }
}

TEST(Files, AtomicWriteLeavesNoTemporary) {
  const auto dir = scratch("atomic");
  write_file_atomic(dir / "a.txt", "hello");
  write_file_atomic(dir / "a.txt", "world");
  EXPECT_EQ(read_file(dir / "a.txt"), "world");
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1);
  std::filesystem::remove_all(dir);
}
