// Integration tests: real SUMO, headless, seconds of simulated time each.
#include "iaplan/common/error.hpp"
#include "iaplan/data/episode_csv.hpp"
#include "iaplan/sim/episode.hpp"
#include "sim/sim_test_helpers.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>

using namespace iaplan;
using namespace iaplan::sim;
using iaplan::sim::test::rows_of;

namespace {

SimConfig highway_config() {
  SimConfig c;
  c.scenario.sumocfg = std::string(IAPLAN_SCENARIO_DIR) + "/highway3/highway_high.sumocfg";
  c.scenario.duration_s = 15.0;
  c.encounter.kind = "swap";
  return c;
}

/// A cut-in: the AV starts `gap` ahead of the target in the adjacent lane and moves into its lane early;
/// the target never asks to change lanes. Deterministic drivers (sigma 0).
SimConfig cut_in_config(double gap_m, double ego_trigger_s) {
  SimConfig c = highway_config();
  c.encounter.gap_m = {-gap_m, -gap_m};
  c.encounter.speed_factor = {0.8, 0.8};
  c.encounter.ego_trigger_s = {ego_trigger_s, ego_trigger_s};
  c.encounter.target_trigger_s = {1000.0, 1000.0};
  c.driver.sigma = {0.0, 0.0};
  c.driver.speed_factor = {0.8, 0.8};  // the HDV wants the AV's speed: it stays behind until the cut-in
  c.driver.tau_s = {1.0, 1.0};
  c.scripted_policy.lane_change_time_s = 3.0;
  return c;
}

double min_accel(const std::vector<VehicleRecord>& rows) {
  double m = 0.0;
  for (const auto& r : rows) {
    m = std::min(m, r.ax_mps2);
  }
  return m;
}

/// Steers hard left forever: drives the AV off the road.
class LeaveRoadPolicy : public AvPolicy {
 public:
  void reset() override {}
  AvCommand step(const AvObservation&) override {
    AvCommand c;
    c.input.steer_rad = 0.05;
    return c;
  }
};

}  // namespace

TEST(CoSim, AvKeepsLaneMappingThroughLaneChangeAndSumoReportsPlantPose) {
  const SimConfig c = highway_config();
  for (int index = 0; index < 3; ++index) {
    const EpisodeResult r = run_episode(c, index, nullptr);
    ASSERT_EQ(r.status, EpisodeStatus::kOk) << r.reason;
    EXPECT_TRUE(r.ego_lane_change_done) << "episode " << index;
    // After the one-step latency SUMO holds exactly the pose our plant produced.
    EXPECT_LT(r.max_av_pose_error_m, 1e-3);
    const auto av = rows_of(r, kEgoId);
    ASSERT_GT(av.size(), 100u);
    for (const auto& row : av) {
      ASSERT_GE(row.lane_index, 0) << "AV unmapped at t=" << row.time_s;
      EXPECT_EQ(row.role, Role::kAv);
    }
    EXPECT_EQ(av.front().lane_index, r.spec.ego_lane);
    EXPECT_EQ(av.back().lane_index, r.spec.ego_target_lane);
    EXPECT_NEAR(r.road.reference.to_frenet({av.back().x_m, av.back().y_m}).d_m,
                r.road.lanes[static_cast<std::size_t>(r.spec.ego_target_lane)].centre_d_m, 0.2);
  }
}

TEST(CoSim, TriggeredHdvLaneChangeHappens) {
  SimConfig c = highway_config();
  c.encounter.gap_m = {-40.0, -40.0};  // well apart: SUMO finds the change safe
  const EpisodeResult r = run_episode(c, 0, nullptr);
  ASSERT_EQ(r.status, EpisodeStatus::kOk) << r.reason;
  EXPECT_TRUE(r.target_lane_change_done);
  EXPECT_GT(r.target_lane_change_time_s, r.spec.target_trigger_s);
  const auto hdv = rows_of(r, kTargetId);
  EXPECT_EQ(hdv.front().lane_index, r.spec.target_lane);
  EXPECT_EQ(hdv.back().lane_index, r.spec.target_target_lane);
  // Continuous lateral motion (--lanechange.duration): intermediate lateral positions exist.
  int intermediate = 0;
  const double d0 = r.road.lanes[static_cast<std::size_t>(r.spec.target_lane)].centre_d_m;
  const double d1 = r.road.lanes[static_cast<std::size_t>(r.spec.target_target_lane)].centre_d_m;
  for (const auto& row : hdv) {
    const double d = r.road.reference.to_frenet({row.x_m, row.y_m}).d_m;
    if (std::abs(d - d0) > 0.3 && std::abs(d - d1) > 0.3) {
      ++intermediate;
    }
  }
  EXPECT_GE(intermediate, 10);
}

TEST(CoSim, HdvBrakesWhenAvCutsIn) {
  const EpisodeResult cut = run_episode(cut_in_config(9.0, 2.0), 0, nullptr);
  const EpisodeResult none = run_episode(cut_in_config(9.0, 1000.0), 0, nullptr);
  ASSERT_EQ(cut.status, EpisodeStatus::kOk) << cut.reason;
  ASSERT_EQ(none.status, EpisodeStatus::kOk) << none.reason;
  EXPECT_TRUE(cut.ego_lane_change_done);
  EXPECT_FALSE(none.ego_lane_change_done);
  const double with_cut = min_accel(rows_of(cut, kTargetId));
  const double without = min_accel(rows_of(none, kTargetId));
  EXPECT_LT(with_cut, -1.0) << "the HDV should brake for the AV cutting in";
  EXPECT_GT(without, -0.3);
}

TEST(CoSim, ResponseProfileIncreasesHeadwayBehindTheAv) {
  auto mean_gap = [](bool profile) {
    SimConfig c = cut_in_config(35.0, 1.0);
    c.scenario.duration_s = 30.0;
    c.driver.speed_factor = {1.0, 1.0};  // the HDV is faster and closes up behind the AV
    c.av_response.enabled = profile;
    const EpisodeResult r = run_episode(c, 0, nullptr);
    EXPECT_EQ(r.status, EpisodeStatus::kOk) << r.reason;
    const auto av = rows_of(r, kEgoId);
    const auto hdv = rows_of(r, kTargetId);
    double sum = 0.0;
    int n = 0;
    for (std::size_t i = 0; i < std::min(av.size(), hdv.size()); ++i) {
      if (av[i].time_s >= 20.0 && av[i].lane_index == hdv[i].lane_index) {
        sum += r.road.reference.to_frenet({av[i].x_m, av[i].y_m}).s_m -
               r.road.reference.to_frenet({hdv[i].x_m, hdv[i].y_m}).s_m;
        ++n;
      }
    }
    EXPECT_GT(n, 50);
    return n > 0 ? sum / n : 0.0;
  };
  const double with_profile = mean_gap(true);
  const double without = mean_gap(false);
  // tau x1.4 and +1.5 m minimum gap at ~24.4 m/s: several metres more.
  EXPECT_GT(with_profile, without + 4.0) << "with " << with_profile << " m, without " << without << " m";
}

TEST(CoSim, SideswipeIsOneCollisionEventSeenByOurBoxes) {
  SimConfig c = cut_in_config(0.0, 1.0);  // side by side, then a 1 s lane change into the HDV
  c.scripted_policy.lane_change_time_s = 1.0;
  const EpisodeResult r = run_episode(c, 0, nullptr);
  ASSERT_EQ(r.status, EpisodeStatus::kOk) << r.reason;
  ASSERT_EQ(r.collisions.size(), 1u);  // one event per pair, however long the boxes overlap
  const CollisionEvent& e = r.collisions.front();
  EXPECT_EQ(e.first, kEgoId);
  EXPECT_EQ(e.second, kTargetId);
  EXPECT_TRUE(e.seen_by_boxes);
  EXPECT_GT(e.time_s, 1.0);
  EXPECT_EQ(r.min_distance_m, 0.0);
}

TEST(CoSim, HdvHdvModeHasTwoSumoDrivenVehicles) {
  SimConfig c = highway_config();
  c.encounter.mode = "hdv_hdv";
  c.encounter.gap_m = {-30.0, -30.0};
  const EpisodeResult r = run_episode(c, 1, nullptr);
  ASSERT_EQ(r.status, EpisodeStatus::kOk) << r.reason;
  const auto ego = rows_of(r, kEgoId);
  ASSERT_FALSE(ego.empty());
  EXPECT_EQ(ego.front().role, Role::kHdv);
  EXPECT_TRUE(r.ego_lane_change_done || r.target_lane_change_done);
}

TEST(CoSim, SameSeedGivesIdenticalEpisodes) {
  SimConfig c = highway_config();
  c.background.vehicles = 3;
  const auto a = data::episode_csv(run_episode(c, 4, nullptr).rows);
  const auto b = data::episode_csv(run_episode(c, 4, nullptr).rows);
  EXPECT_EQ(a, b);
  c.seed = 2;
  EXPECT_NE(a, data::episode_csv(run_episode(c, 4, nullptr).rows));
}

// Leaving the road is an outcome of the driving, not a failed run: the episode ends there with the time and
// place recorded, and it counts as a crash.
TEST(CoSim, AvLeavingTheRoadIsARoadDepartureNotAFailedRun) {
  LeaveRoadPolicy policy;  // steers left, off the 3-lane road
  const EpisodeResult r = run_episode(highway_config(), 0, &policy);
  ASSERT_EQ(r.status, EpisodeStatus::kOk) << r.reason;
  EXPECT_TRUE(r.road_departure.happened);
  EXPECT_TRUE(r.metrics.road_departure);
  EXPECT_TRUE(r.metrics.crash);
  EXPECT_FALSE(r.metrics.collision);
  // Where: just beyond the left edge (d > 10.5 m), at a time before the episode's end, which is when it ended.
  EXPECT_GT(r.metrics.road_departure_d_m, r.road.left_edge_d_m(0.0));
  EXPECT_LT(r.metrics.road_departure_d_m, r.road.left_edge_d_m(0.0) + 1.0);
  EXPECT_LT(r.metrics.road_departure_time_s, highway_config().scenario.duration_s);
  EXPECT_NEAR(r.simulated_s, r.metrics.road_departure_time_s - highway_config().scenario.step_length_s, 1e-9);
  // The AV's box was beyond the edge before its centre was.
  EXPECT_LT(r.metrics.min_road_edge_margin_m, 0.0);
}

TEST(CoSim, SumoErrorInsideAnEpisodeIsAResultNotAnException) {
  SimConfig c = highway_config();
  c.encounter.start_s_m = {2500.0, 2500.0};  // beyond the end of the 2 km road
  c.encounter.gap_m = {0.0, 0.0};
  const EpisodeResult r = run_episode(c, 0, nullptr);
  EXPECT_EQ(r.status, EpisodeStatus::kFailed);
  EXPECT_FALSE(r.reason.empty());
}

TEST(CoSim, RunsOnACurvedTwoLaneRoadWithAnotherRouteId) {
  SimConfig c = highway_config();
  c.scenario.sumocfg = std::string(IAPLAN_SCENARIO_DIR) + "/curved2/curved.sumocfg";
  c.scenario.duration_s = 20.0;
  c.encounter.start_s_m = {150.0, 150.0};  // the lane change happens in the curve
  const EpisodeResult r = run_episode(c, 0, nullptr);
  ASSERT_EQ(r.status, EpisodeStatus::kOk) << r.reason;
  EXPECT_EQ(r.road.lanes.size(), 2u);
  EXPECT_NEAR(r.road.lanes[0].width_m, 3.25, 1e-6);
  EXPECT_TRUE(r.ego_lane_change_done);
  EXPECT_LT(r.max_av_pose_error_m, 1e-3);
}

TEST(CoSim, LaneCountChangingAlongTheRouteIsReadAndDriven) {
  // lanedrop: 3 lanes, a 4th added on the right on the second edge (304-704 m), 3 again on the third.
  SimConfig c = highway_config();
  c.scenario.sumocfg = std::string(IAPLAN_SCENARIO_DIR) + "/lanedrop/lanedrop.sumocfg";
  c.scenario.duration_s = 12.0;
  c.encounter.start_s_m = {200.0, 200.0};
  c.encounter.gap_m = {10.0, 10.0};
  c.background.vehicles = 10;
  c.background.span_m = 300.0;
  const EpisodeResult r = run_episode(c, 3, nullptr);
  ASSERT_EQ(r.status, EpisodeStatus::kOk) << r.reason;
  ASSERT_EQ(r.road.lanes.size(), 3u);
  ASSERT_EQ(r.road.sections.size(), 2u);
  EXPECT_NEAR(r.road.sections[0].s_begin_m, 304.0, 1.0);
  EXPECT_EQ(r.road.sections[0].lanes.size(), 4u);
  EXPECT_NEAR(r.road.sections[0].lanes[0].centre_d_m, -1.75, 1e-6);  // the added lane, right of the reference
  EXPECT_NEAR(r.road.sections[0].lanes[1].centre_d_m, r.road.lanes[0].centre_d_m, 1e-6);
  EXPECT_EQ(r.road.sections[1].lanes.size(), 3u);
  // SUMO's 8 m junctions between the edges: the added lane opens across the first, the dropped one narrows
  // away across the second.
  EXPECT_NEAR(r.road.sections[0].taper_m, 8.0, 1e-6);
  EXPECT_NEAR(r.road.sections[1].taper_m, 8.0, 1e-6);
  EXPECT_NEAR(r.road.drivable_right_edge_d_m(r.road.sections[0].s_begin_m - 4.0), -1.75, 1e-6);
  EXPECT_NEAR(r.road.drivable_right_edge_d_m(r.road.sections[1].s_begin_m - 4.0), -1.75, 1e-6);
  EXPECT_TRUE(r.ego_lane_change_done);
  EXPECT_LT(r.max_av_pose_error_m, 1e-3);
  // The AV crosses into the 4-lane section, where SUMO's index of its lane is one higher than our
  // first-section index of the same lane: every logged AV lane agrees with the road's lane at (s, d).
  bool crossed = false;
  for (const auto& row : rows_of(r, "ego")) {
    const Frenet f = r.road.reference.to_frenet({row.x_m, row.y_m});
    crossed = crossed || f.s_m > r.road.sections[0].s_begin_m + 5.0;
    const int lane = r.road.lane_at(f.s_m, f.d_m);
    // Away from the junction and from lane borders (where SUMO maps the moved AV one step late).
    if (lane >= 0 && std::abs(f.s_m - r.road.sections[0].s_begin_m) > 10.0 &&
        std::abs(f.d_m - r.road.lane(f.s_m, lane).centre_d_m) < 1.0) {
      EXPECT_EQ(row.lane_index, lane) << "t = " << row.time_s << " s = " << f.s_m;
    }
  }
  EXPECT_TRUE(crossed);
  // Background vehicles placed beyond the first edge are inserted there (on a route from their edge).
  int beyond = 0;
  for (const auto& row : r.rows) {
    if (row.role == Role::kBackground && row.time_s < 0.15 &&
        r.road.reference.to_frenet({row.x_m, row.y_m}).s_m > r.road.sections[0].s_begin_m) {
      ++beyond;
    }
  }
  EXPECT_GT(beyond, 0);
}

TEST(CoSim, EncounterStartingPastALayoutChangeIsRefusedNamingTheKeys) {
  SimConfig c = highway_config();
  c.scenario.sumocfg = std::string(IAPLAN_SCENARIO_DIR) + "/lanedrop/lanedrop.sumocfg";
  c.encounter.start_s_m = {250.0, 320.0};
  try {
    run_episode(c, 0, nullptr);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("the lane layout changes at s = 304"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("encounter.start_s_m up to 320.0 m"), std::string::npos) << e.what();
  }
}

TEST(CoSim, MissingScenarioIsAnInputErrorNamingIt) {
  SimConfig c = highway_config();
  c.scenario.sumocfg = "/nonexistent/road.sumocfg";
  try {
    run_episode(c, 0, nullptr);
    FAIL() << "expected InputError";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/road.sumocfg"), std::string::npos) << e.what();
  }
}

// Every road of the road family (sumo_scenarios/roads/, docs/roads.md) and every shipped scenario: the road
// frame built from the network agrees with SUMO's lane centre lines along the whole route (load_road refuses
// a road where a lane is more than 0.3 m from SUMO's). Before the vertex headings leaned towards the longer
// segment, the lanes after a 2° turn at a lane drop lay 1.8 m beside SUMO's, and those of the shipped curved
// roads up to 1.7 m beside them on the straights after their curves.
TEST(CoSim, RoadFrameAgreesWithSumoLanesOnEveryGeneratedAndShippedRoad) {
  namespace fs = std::filesystem;
  std::vector<std::string> scenarios;
  for (const auto& dir : fs::directory_iterator(std::string(IAPLAN_SCENARIO_DIR) + "/roads")) {
    if (dir.is_directory()) {
      scenarios.push_back((dir.path() / (dir.path().filename().string() + ".sumocfg")).string());
    }
  }
  ASSERT_GE(scenarios.size(), 14u);  // 6 tuning and 8 held-out roads
  for (const char* shipped :
       {"/curved2/curved.sumocfg", "/narrow4to3/narrow4to3.sumocfg", "/scurve3/scurve3.sumocfg",
        "/widen2to3/widen2to3.sumocfg", "/merge/merge_high.sumocfg", "/lanedrop/lanedrop.sumocfg"}) {
    scenarios.push_back(std::string(IAPLAN_SCENARIO_DIR) + shipped);
  }
  for (const std::string& scenario : scenarios) {
    SimConfig c = highway_config();
    c.scenario.sumocfg = scenario;
    c.scenario.route_id = scenario.find("curved2") != std::string::npos ? "through" : "main";
    c.encounter.kind = "lane_end";
    EXPECT_NO_THROW(load_road(c)) << scenario;
  }
}

// A route that starts on a one-lane on-ramp and merges through an acceleration lane (sumo_scenarios/roads/t07,
// docs/roads.md): the road frame follows the through lanes upstream of the join, the acceleration lane lies right
// of them (negative d) from the join to its end, and the forced merge starts the AV in it with the target and the
// platoon beside it, those behind the join on the through lanes upstream (on SUMO's route from their edge). It was
// refused: "the route's road has 1 lane(s); the lane-exchange encounter needs at least 2".
TEST(CoSim, OnRampRouteMergesThroughItsAccelerationLane) {
  SimConfig c = highway_config();
  c.scenario.sumocfg = std::string(IAPLAN_SCENARIO_DIR) + "/roads/t07/t07.sumocfg";
  c.scenario.duration_s = 20.0;
  c.encounter.kind = "lane_end";
  c.encounter.gap_m = {-15.0, 5.0};
  c.encounter.ego_trigger_s = {0.5, 1.5};
  int upstream = 0;
  for (int episode = 0; episode < 4; ++episode) {
    const EpisodeResult r = run_episode(c, episode, nullptr);
    ASSERT_EQ(r.status, EpisodeStatus::kOk) << r.reason;
    ASSERT_EQ(r.road.lanes.size(), 2u);  // the through lanes where the frame begins, not the ramp
    ASSERT_EQ(r.road.sections.size(), 2u);
    const RoadSection& accel = r.road.sections[0];
    ASSERT_EQ(accel.lanes.size(), 3u);
    EXPECT_NEAR(accel.lanes[0].centre_d_m, -1.8, 1e-6);  // the acceleration lane
    EXPECT_NEAR(accel.lanes[1].centre_d_m, r.road.lanes[0].centre_d_m, 1e-6);
    EXPECT_NEAR(accel.s_begin_m, 350.0, 3.0);
    EXPECT_NEAR(r.road.sections[1].s_begin_m, 604.0, 3.0);
    EXPECT_EQ(r.spec.ego_lane, 0);
    EXPECT_GE(r.spec.ego_start_s_m, accel.s_begin_m);
    EXPECT_TRUE(r.ego_lane_change_done) << episode;
    EXPECT_LT(r.max_av_pose_error_m, 1e-3);
    for (const auto& row : r.rows) {
      upstream += row.role == Role::kBackground && row.time_s < 0.15 &&
                  r.road.reference.to_frenet({row.x_m, row.y_m}).s_m < accel.s_begin_m - 10.0;
    }
  }
  EXPECT_GT(upstream, 0);  // platoon vehicles inserted on the through lanes before the join
}
