// The encounter population of the teacher's data (docs/scenario.md): what sample_episode draws for follow and
// cut-in encounters, and, in real SUMO, that the target's future depends on the ego's decision.
#include "iaplan/sim/episode.hpp"
#include "sim/sim_test_helpers.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

using namespace iaplan;
using namespace iaplan::sim;
using iaplan::sim::test::rows_of;

namespace {

SimConfig reactive_config() {
  SimConfig c;
  c.scenario.sumocfg = std::string(IAPLAN_SCENARIO_DIR) + "/highway3/highway_high.sumocfg";
  c.scenario.duration_s = 20.0;
  c.encounter.mode = "hdv_hdv";
  c.encounter.kind = "random";
  c.encounter.follow_probability = 0.4;
  c.encounter.follow_cut_out_probability = 0.25;
  c.encounter.cut_in_probability = 0.5;
  c.encounter.cut_in_gap_m = {3.0, 18.0};
  c.encounter.cut_in_speed_ratio = {1.0, 1.1};
  c.encounter.target_starts_at_desired_speed = true;
  c.encounter.ego_trigger_s = {3.0, 12.0};
  return c;
}

}  // namespace

TEST(Encounters, KindsComeInTheConfiguredSharesWithTheirGeometry) {
  const SimConfig c = reactive_config();
  const RoadGeometry road = load_road(c);
  std::map<std::string, int> count;
  int follow_staying = 0;
  constexpr int kEpisodes = 2000;
  for (int i = 0; i < kEpisodes; ++i) {
    const EpisodeSpec s = sample_episode(c, road, i);
    ++count[s.kind];
    const double limit = road.lanes[static_cast<std::size_t>(s.target_lane)].speed_limit_mps;
    if (s.kind == "cut_in") {
      EXPECT_EQ(std::abs(s.ego_lane - s.target_lane), 1) << i;
      EXPECT_EQ(s.ego_target_lane, s.target_lane) << i;
      EXPECT_EQ(s.target_target_lane, s.target_lane) << i;
      EXPECT_TRUE(s.ego_changes_lane) << i;
      EXPECT_TRUE(std::isinf(s.target_trigger_s)) << i;
      const double gap = s.ego_start_s_m - s.target_start_s_m - c.vehicle.length_m;  // centres one length apart
      EXPECT_GE(gap, 3.0 - 1e-9) << i;
      EXPECT_LE(gap, 18.0 + 1e-9) << i;
      EXPECT_NEAR(s.target_speed_mps, s.target_driver.speed_factor * limit, 1e-9) << i;
      EXPECT_GE(s.target_speed_mps / s.ego_speed_mps, 1.0 - 1e-9) << i;
      EXPECT_LE(s.target_speed_mps / s.ego_speed_mps, 1.1 + 1e-9) << i;
    } else if (s.kind == "follow") {
      EXPECT_EQ(s.target_lane, s.ego_lane) << i;
      EXPECT_LT(s.target_start_s_m, s.ego_start_s_m) << i;
      follow_staying += s.ego_changes_lane ? 0 : 1;
    } else {
      EXPECT_NEAR(s.target_speed_mps, s.target_driver.speed_factor * limit, 1e-9) << i;
    }
  }
  // follow 0.4; cut-in half of the rest; binomial 3-sigma bands over 2000 draws.
  EXPECT_NEAR(count["follow"] / double(kEpisodes), 0.4, 0.035);
  EXPECT_NEAR(count["cut_in"] / double(kEpisodes), 0.3, 0.035);
  EXPECT_NEAR(count["swap"] + count["merge"], 0.3 * kEpisodes, 0.035 * kEpisodes);
  // The ego stays in the target's lane in 1 − 0.25 of follow encounters (its first decision is the cut-out,
  // drawn with ego_lane_change_probability 1).
  EXPECT_NEAR(follow_staying / double(count["follow"]), 0.75, 0.06);
}

TEST(Encounters, NewKindsLeaveTheOtherEpisodesAsTheyWere) {
  // Switching the cut-in share on changes only the episodes that become cut-ins: the others are drawn from
  // the same streams as before (the data of existing configs stays byte-identical).
  SimConfig before = reactive_config();
  before.encounter.cut_in_probability = 0.0;
  before.encounter.target_starts_at_desired_speed = false;
  SimConfig after = before;
  after.encounter.cut_in_probability = 0.5;
  const RoadGeometry road = load_road(before);
  int compared = 0;
  for (int i = 0; i < 300; ++i) {
    const EpisodeSpec a = sample_episode(before, road, i), b = sample_episode(after, road, i);
    if (b.kind == "cut_in") {
      continue;
    }
    ++compared;
    EXPECT_EQ(a.kind, b.kind) << i;
    EXPECT_EQ(a.ego_start_s_m, b.ego_start_s_m) << i;
    EXPECT_EQ(a.target_start_s_m, b.target_start_s_m) << i;
    EXPECT_EQ(a.target_speed_mps, b.target_speed_mps) << i;
    EXPECT_EQ(a.ego_actions.size(), b.ego_actions.size()) << i;
    EXPECT_EQ(a.background.size(), b.background.size()) << i;
  }
  EXPECT_GT(compared, 150);
}

TEST(Encounters, InASumoCutInTheTargetsFutureDependsOnWhenTheEgoCutsIn) {
  // One cut-in scene, run twice in SUMO: the ego moves in front of the target at 4 s, or never (trigger past
  // the end). Deterministic drivers; the target keeps its lane in both. Behind the cut-in it brakes and
  // covers less road over the 5 s after the trigger; without it, it cruises.
  SimConfig c = reactive_config();
  c.encounter.follow_probability = 0.0;
  c.encounter.cut_in_probability = 1.0;
  c.encounter.cut_in_gap_m = {6.0, 6.0};
  c.encounter.cut_in_speed_ratio = {1.08, 1.08};
  c.encounter.ego_trigger_s = {4.0, 4.0};
  c.encounter.target_response.yield_probability = 0.0;
  c.encounter.target_response.contest_probability = 0.0;
  c.driver.sigma = {0.0, 0.0};
  c.scenario.duration_s = 12.0;
  SimConfig never = c;
  never.encounter.ego_trigger_s = {1000.0, 1000.0};
  const EpisodeResult cut = run_episode(c, 3, nullptr);
  const EpisodeResult keep = run_episode(never, 3, nullptr);
  ASSERT_EQ(cut.status, EpisodeStatus::kOk) << cut.reason;
  ASSERT_EQ(keep.status, EpisodeStatus::kOk) << keep.reason;
  ASSERT_EQ(cut.spec.kind, "cut_in");
  EXPECT_TRUE(cut.ego_lane_change_done);
  EXPECT_FALSE(keep.ego_lane_change_done);
  const auto travelled = [](const EpisodeResult& r, double from_s, double to_s) {
    double metres = 0.0, min_ax = 0.0;
    const auto rows = rows_of(r, kTargetId);
    for (std::size_t k = 1; k < rows.size(); ++k) {
      if (rows[k].time_s > from_s + 1e-6 && rows[k].time_s <= to_s + 1e-6) {
        metres += std::hypot(rows[k].x_m - rows[k - 1].x_m, rows[k].y_m - rows[k - 1].y_m);
        min_ax = std::min(min_ax, rows[k].ax_mps2);
      }
    }
    return std::make_pair(metres, min_ax);
  };
  const auto [cut_m, cut_ax] = travelled(cut, 4.0, 9.0);
  const auto [keep_m, keep_ax] = travelled(keep, 4.0, 9.0);
  ASSERT_GT(keep_m, 50.0);
  RecordProperty("travelled_m", std::to_string(cut_m) + " vs " + std::to_string(keep_m) + ", min ax " +
                                    std::to_string(cut_ax) + " vs " + std::to_string(keep_ax));
  EXPECT_LT(cut_m, keep_m - 2.0) << "cut-in " << cut_m << " m, none " << keep_m << " m";
  EXPECT_LT(cut_ax, -1.0);
  EXPECT_GT(keep_ax, -0.5);
}

namespace {

SimConfig lane_end_config() {
  SimConfig c;
  c.scenario.sumocfg = std::string(IAPLAN_SCENARIO_DIR) + "/merge/merge_high.sumocfg";
  c.scenario.duration_s = 20.0;
  c.encounter.kind = "lane_end";
  c.encounter.gap_m = {-15.0, 5.0};
  c.encounter.ego_trigger_s = {0.5, 1.5};
  return c;
}

}  // namespace

// The forced merge (configs/merge.yaml): the ego starts in the lane that ends, its drawn distance before the
// end; the target and a platoon at the drawn time gaps drive in the lane beside it that continues, each
// platoon HDV with a response of its own.
TEST(Encounters, LaneEndPutsTheEgoInTheEndingLaneBesideAPlatoon) {
  const SimConfig c = lane_end_config();
  const RoadGeometry road = load_road(c);
  std::map<int, int> responses;
  for (int index = 0; index < 60; ++index) {
    const EpisodeSpec spec = sample_episode(c, road, index);
    ASSERT_EQ(spec.kind, "lane_end");
    EXPECT_EQ(spec.ego_lane, 0);  // the ending lane of sumo_scenarios/merge
    EXPECT_EQ(spec.ego_target_lane, 1);
    EXPECT_EQ(spec.target_lane, 1);
    EXPECT_NEAR(spec.lane_end_s_m, 600.0, 6.0);  // where the next edge begins, past the junction
    const double to_end = spec.lane_end_s_m - spec.ego_start_s_m;
    EXPECT_GE(to_end, c.encounter.lane_end.distance_m.min - 1e-9);
    EXPECT_LE(to_end, c.encounter.lane_end.distance_m.max + 1e-9);
    EXPECT_GE(static_cast<int>(spec.background.size()), 3);  // 4–8, minus any beyond the road's start
    std::vector<double> lane1 = {spec.target_start_s_m};
    for (const auto& b : spec.background) {
      // The lane beside the ending one, by its index at the vehicle's own place: 1 before the lane end, 0 on the
      // two-lane edge after it (until 2026-12-25 index 1 there too, the other lane).
      EXPECT_EQ(b.lane, b.start_s_m < spec.lane_end_s_m ? 1 : 0) << b.start_s_m;
      EXPECT_EQ(b.lane, road.lane_at(b.start_s_m, road.lanes[1].centre_d_m));
      lane1.push_back(b.start_s_m);
      ++responses[static_cast<int>(b.response.kind)];
    }
    std::sort(lane1.begin(), lane1.end());
    for (std::size_t k = 1; k < lane1.size(); ++k) {
      const double bumper_gap = lane1[k] - lane1[k - 1] - c.vehicle.length_m;
      EXPECT_GE(bumper_gap, 2.5 + 1.0 * spec.target_speed_mps - 1e-6);  // at least 1 s + SUMO's min gap
      EXPECT_LE(bumper_gap, 2.5 + 3.0 * spec.target_speed_mps + 1e-6);
    }
  }
  // All three answers occur (av_response.target_response: yield 0.25, contest 0.4).
  EXPECT_EQ(responses.size(), 3u);
}

// In SUMO with the scripted AV: the platoon drives, the AV merges or not, and leaving the road at the lane's
// end is counted, never a failed run.
TEST(Encounters, LaneEndRunsInSumoWithEveryOutcomeCounted) {
  const SimConfig c = lane_end_config();
  for (int index = 0; index < 4; ++index) {
    const EpisodeResult r = run_episode(c, index, nullptr);
    ASSERT_EQ(r.status, EpisodeStatus::kOk) << r.reason;
    EXPECT_EQ(r.spec.kind, "lane_end");
    EXPECT_EQ(r.metrics.merge_success, r.metrics.lane_change_completed && !r.metrics.crash);
    EXPECT_GT(r.metrics.mean_speed_mps, 0.0);
    EXPECT_GE(r.metrics.max_imposed_decel_mps2, 0.0);
    EXPECT_EQ(r.metrics.imposed_hard_braking, r.metrics.max_imposed_decel_mps2 >= sim::kHardBraking_mps2);
  }
}

namespace {

/// The largest distance between one vehicle's positions at the same step of two runs of one episode, over
/// every vehicle in both.
double largest_difference_m(const EpisodeResult& a, const EpisodeResult& b) {
  std::map<std::pair<std::string, long>, const VehicleRecord*> at;
  for (const auto& r : a.rows) {
    at[{r.vehicle_id, std::lround(r.time_s * 10.0)}] = &r;
  }
  double largest_m = -1.0;
  for (const auto& r : b.rows) {
    const auto it = at.find({r.vehicle_id, std::lround(r.time_s * 10.0)});
    if (it != at.end()) {
      largest_m = std::max(largest_m, std::hypot(r.x_m - it->second->x_m, r.y_m - it->second->y_m));
    }
  }
  return largest_m;
}

}  // namespace

namespace {

/// `b` draws the encounter of `a`: the same SUMO seed, starts and target driver, and `a`'s background HDVs first,
/// in the same places (b may add vehicles after them).
void expect_same_encounter(const EpisodeSpec& a, const EpisodeSpec& b) {
  EXPECT_EQ(a.sumo_seed, b.sumo_seed);
  EXPECT_DOUBLE_EQ(a.ego_start_s_m, b.ego_start_s_m);
  EXPECT_DOUBLE_EQ(a.target_start_s_m, b.target_start_s_m);
  EXPECT_DOUBLE_EQ(a.target_driver.tau_s, b.target_driver.tau_s);
  ASSERT_GE(b.background.size(), a.background.size());
  for (std::size_t i = 0; i < a.background.size(); ++i) {
    EXPECT_EQ(a.background[i].id, b.background[i].id);
    EXPECT_DOUBLE_EQ(a.background[i].start_s_m, b.background[i].start_s_m);
  }
}

}  // namespace

// driver.car_following_model: EIDM hands every HDV to SUMO's extended IDM, whose reaction time (treaction,
// driver.reaction_s) is each HDV's own type in an additional file. The same forced-merge episodes, drawn from
// the same seeds, run under Krauss, EIDM at 0.5 s and EIDM at 1.5 s without a collision, and the HDVs drive
// differently under each; Krauss is the default and what every shipped config runs.
TEST(Encounters, EidmDriversWithTheirReactionTimesRunTheSameEpisodesCollisionFree) {
  SimConfig krauss = lane_end_config();
  krauss.encounter.mode = "hdv_hdv";
  ASSERT_EQ(krauss.driver.car_following_model, "Krauss");
  SimConfig eidm = krauss;
  eidm.driver.car_following_model = "EIDM";
  SimConfig slow = eidm;
  slow.driver.reaction_s = {1.5, 1.5};
  for (int index = 0; index < 3; ++index) {
    const EpisodeResult a = run_episode(krauss, index, nullptr);
    const EpisodeResult b = run_episode(eidm, index, nullptr);
    const EpisodeResult c = run_episode(slow, index, nullptr);
    for (const EpisodeResult* r : {&a, &b, &c}) {
      ASSERT_EQ(r->status, EpisodeStatus::kOk) << r->reason;
      EXPECT_TRUE(r->collisions.empty()) << "episode " << index;
      EXPECT_EQ(r->spec.target_start_s_m, a.spec.target_start_s_m);  // the same draw of the encounter
    }
    EXPECT_DOUBLE_EQ(c.spec.target_driver.reaction_s, 1.5);
    const double krauss_eidm_m = largest_difference_m(a, b);
    const double eidm_slow_m = largest_difference_m(b, c);
    RecordProperty("episode" + std::to_string(index) + "_m",
                   std::to_string(krauss_eidm_m) + " " + std::to_string(eidm_slow_m));
    EXPECT_GT(krauss_eidm_m, 1.0) << "episode " << index << ": Krauss and EIDM";
    EXPECT_GT(eidm_slow_m, 0.5) << "episode " << index << ": EIDM at 0.5 and 1.5 s";
  }
}

// The reaction times come from a stream of their own: every other draw of an EIDM episode is the Krauss
// episode's, so that the two populations differ in the drivers' model only; each HDV draws its own.
TEST(Encounters, EidmReactionTimesAreDrawnPerHdvWithoutChangingTheEncounter) {
  SimConfig krauss = lane_end_config();
  krauss.encounter.mode = "hdv_hdv";
  SimConfig eidm = krauss;
  eidm.driver.car_following_model = "EIDM";
  eidm.driver.reaction_s = {0.7, 1.5};
  const RoadGeometry road = load_road(krauss);
  for (int index = 0; index < 5; ++index) {
    const EpisodeSpec a = sample_episode(krauss, road, index);
    const EpisodeSpec b = sample_episode(eidm, road, index);
    expect_same_encounter(a, b);
    EXPECT_DOUBLE_EQ(a.target_driver.reaction_s, 0.5);  // Krauss: the unused default
    ASSERT_EQ(a.background.size(), b.background.size());
    ASSERT_FALSE(b.background.empty());
    std::set<double> drawn{b.ego_driver.reaction_s, b.target_driver.reaction_s};
    for (const auto& v : b.background) {
      drawn.insert(v.driver.reaction_s);
    }
    for (double r : drawn) {
      EXPECT_GE(r, 0.7);
      EXPECT_LE(r, 1.5);
    }
    EXPECT_EQ(drawn.size(), b.background.size() + 2) << "one draw per HDV";
  }
}

// background.speed_changes: every HDV but the ego and the target (here the forced merge's platoon) brakes or
// accelerates at drawn times, from a stream of its own: the rest of the episode is drawn as without them, the
// changes lie inside the episode, one HDV's do not overlap, and they come in the configured share and ranges.
TEST(Encounters, SpeedChangesAreDrawnPerHdvWithoutChangingTheEncounter) {
  SimConfig plain = lane_end_config();
  plain.encounter.mode = "hdv_hdv";
  SimConfig changing = plain;
  SpeedChangeConfig& sc = changing.background.speed_changes;
  sc.rate_per_s = 0.3;
  sc.accel_mps2 = {1.5, 3.5};
  sc.duration_s = {1.0, 3.0};
  sc.min_gap_s = 1.5;
  sc.brake_probability = 0.7;
  const RoadGeometry road = load_road(plain);
  int brakes = 0;
  int changes = 0;
  for (int index = 0; index < 20; ++index) {
    const EpisodeSpec a = sample_episode(plain, road, index);
    const EpisodeSpec b = sample_episode(changing, road, index);
    expect_same_encounter(a, b);
    ASSERT_EQ(a.background.size(), b.background.size());
    for (std::size_t i = 0; i < b.background.size(); ++i) {
      EXPECT_TRUE(a.background[i].speed_changes.empty());
      double free_from_s = 0.0;
      for (const auto& c : b.background[i].speed_changes) {
        EXPECT_GE(c.time_s, free_from_s + sc.min_gap_s - 1e-9) << "episode " << index;
        EXPECT_LE(c.time_s, changing.scenario.duration_s - 1.0);
        EXPECT_GE(std::abs(c.accel_mps2), 1.5);
        EXPECT_LE(std::abs(c.accel_mps2), 3.5);
        EXPECT_GE(c.duration_s, 1.0);
        EXPECT_LE(c.duration_s, 3.0);
        free_from_s = c.time_s + c.duration_s;
        brakes += c.accel_mps2 < 0.0 ? 1 : 0;
        ++changes;
      }
    }
  }
  // About 0.3 / s over 19 s less the gaps and holds: several per HDV, 6-13 HDVs per episode.
  ASSERT_GT(changes, 200);
  EXPECT_NEAR(static_cast<double>(brakes) / changes, 0.7, 0.08);
}

// In SUMO, a drawn braking change slows the HDV by at least most of the held deceleration times its duration
// (SUMO's safe speed to the leader can slow it further), and the platoon stays collision free.
TEST(Encounters, HdvSpeedChangesMakeThePlatoonBrakeInSumo) {
  SimConfig c = lane_end_config();
  c.encounter.mode = "hdv_hdv";
  c.driver.car_following_model = "EIDM";
  c.driver.reaction_s = {0.7, 1.5};
  c.background.speed_changes.rate_per_s = 0.2;
  c.background.speed_changes.accel_mps2 = {2.0, 3.0};
  c.background.speed_changes.duration_s = {1.5, 2.5};
  c.background.speed_changes.brake_probability = 1.0;
  int checked = 0;
  for (int index = 0; index < 3; ++index) {
    const EpisodeResult r = run_episode(c, index, nullptr);
    ASSERT_EQ(r.status, EpisodeStatus::kOk) << r.reason;
    EXPECT_TRUE(r.collisions.empty()) << "episode " << index;
    std::map<std::pair<std::string, long>, double> speed;
    for (const auto& row : r.rows) {
      speed[{row.vehicle_id, std::lround(row.time_s * 10.0)}] = row.vx_mps;
    }
    for (const auto& b : r.spec.background) {
      for (const auto& change : b.speed_changes) {
        const long from = static_cast<long>(std::ceil(change.time_s * 10.0 - 1e-9));
        const long to = from + std::lround(change.duration_s * 10.0) + 1;
        const auto v0 = speed.find({b.id, from});
        const auto v1 = speed.find({b.id, to});
        const double drop_mps = -change.accel_mps2 * change.duration_s;
        if (v0 == speed.end() || v1 == speed.end() || v0->second < drop_mps + 1.0) {
          continue;  // not on the road for the whole change, or it would stop
        }
        EXPECT_LE(v1->second, v0->second - 0.7 * drop_mps)
            << b.id << " in episode " << index << " at " << change.time_s << " s";
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 10);
}

// A forced merge in traffic: background.vehicles are placed around the lane_end encounter (its ego, target and
// platoon), at the configured spacing and outside the clear zone, from a stream of their own: the platoon and the
// rest of the episode are drawn as without them. In SUMO the episodes run, with the vehicles SUMO could not
// insert dropped.
TEST(Encounters, LaneEndPlacesBackgroundTrafficAroundItsPlatoon) {
  SimConfig alone = lane_end_config();
  alone.encounter.mode = "hdv_hdv";
  SimConfig traffic = alone;
  traffic.background.vehicles = 12;
  const RoadGeometry road = load_road(alone);
  int placed = 0;
  for (int index = 0; index < 20; ++index) {
    const EpisodeSpec a = sample_episode(alone, road, index);
    const EpisodeSpec b = sample_episode(traffic, road, index);
    expect_same_encounter(a, b);  // the platoon comes first, as without traffic
    std::vector<std::pair<int, double>> all = {{b.ego_lane, b.ego_start_s_m}, {b.target_lane, b.target_start_s_m}};
    for (const auto& v : b.background) {
      all.emplace_back(v.lane, v.start_s_m);
    }
    for (std::size_t i = a.background.size(); i < b.background.size(); ++i) {
      const auto& v = b.background[i];
      EXPECT_EQ(v.id.rfind("bg", 0), 0U);
      EXPECT_GE(std::abs(v.start_s_m - b.ego_start_s_m), traffic.background.clear_zone_m);
      EXPECT_GE(std::abs(v.start_s_m - b.target_start_s_m), traffic.background.clear_zone_m);
      for (std::size_t j = 0; j < all.size(); ++j) {
        if (j != i + 2 && all[j].first == v.lane) {
          EXPECT_GE(std::abs(all[j].second - v.start_s_m), traffic.background.min_spacing_m) << v.id;
        }
      }
      ++placed;
    }
  }
  EXPECT_GT(placed, 100);
  // SUMO refuses some (in the ending lane too close to its end at their speed); the episode runs without them.
  std::set<std::string> seen;
  for (int index = 0; index < 3; ++index) {
    const EpisodeResult r = run_episode(traffic, index, nullptr);
    ASSERT_EQ(r.status, EpisodeStatus::kOk) << r.reason;
    for (const auto& row : r.rows) {
      if (row.vehicle_id.rfind("bg", 0) == 0) {
        seen.insert(std::to_string(index) + row.vehicle_id);
      }
    }
  }
  EXPECT_GT(seen.size(), 10U);
}
