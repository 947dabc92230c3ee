// Encounter sampling (DESIGN.md §4): everything random about an episode, drawn from (run seed, episode index).
#include "iaplan/sim/episode.hpp"

#include "iaplan/common/error.hpp"

#include "sim/rng.hpp"
#include "sim/road_network.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace iaplan::sim {
namespace {

double draw(EpisodeRng& rng, const Interval& range) { return rng.uniform(range.min, range.max); }

EpisodeSpec::Driver draw_driver(EpisodeRng& rng, const DriverConfig& c) {
  EpisodeSpec::Driver d;
  d.speed_factor = draw(rng, c.speed_factor);
  d.sigma = draw(rng, c.sigma);
  d.tau_s = draw(rng, c.tau_s);
  d.accel_mps2 = draw(rng, c.accel_mps2);
  d.decel_mps2 = draw(rng, c.decel_mps2);
  d.lc_assertive = draw(rng, c.lc_assertive);
  d.lc_cooperative = draw(rng, c.lc_cooperative);
  return d;
}

}  // namespace

namespace {

constexpr double kInsertionMargin_m = 1.0;  // beyond SUMO's own insertion gap, for rounding and its step

// The first lane that ends along the road: the layout it belongs to (the route's first, or a later section's:
// an on-ramp's acceleration lane exists only from the join on), where that layout begins, the lane's index in
// it and where it ends (the first section without a lane at its centre offset). False when every lane continues.
struct EndingLane {
  const std::vector<LaneInfo>* layout = nullptr;
  double layout_begin_s_m = 0.0;
  int lane = 0;
  double end_s_m = 0.0;
};

bool first_ending_lane(const RoadGeometry& road, EndingLane& out) {
  const std::vector<LaneInfo>* layout = &road.lanes;
  double begin_s_m = 0.0;
  for (const RoadSection& section : road.sections) {
    for (const LaneInfo& l : *layout) {
      if (road.lane_at(section.s_begin_m + 1e-6, l.centre_d_m) < 0) {
        out = {layout, begin_s_m, l.index, section.s_begin_m};
        return true;
      }
    }
    layout = &section.lanes;
    begin_s_m = section.s_begin_m;
  }
  return false;
}

EpisodeSpec::TargetResponse draw_response(EpisodeRng& rng, const TargetResponseConfig& tr) {
  using Kind = EpisodeSpec::TargetResponse::Kind;
  EpisodeSpec::TargetResponse r;
  const double u = rng.unit();
  r.kind = u < tr.yield_probability                            ? Kind::kYield
           : u < tr.yield_probability + tr.contest_probability ? Kind::kContest
                                                               : Kind::kNone;
  r.reaction_s = draw(rng, tr.reaction_s);
  r.duration_s = draw(rng, tr.duration_s);
  r.yield_headway_s = draw(rng, tr.yield_headway_s);
  r.contest_accel_mps2 = draw(rng, tr.contest_accel_mps2);
  return r;
}

// kind lane_end: the ego in the lane that ends, `distance_m` before its end, asked to change into the lane
// beside it that continues; the target HDV beside it (gap_m), and a platoon in that lane around the target at
// the drawn time gaps, each platoon HDV with its own response to a cut-in. Its own random stream.
void sample_lane_end(const SimConfig& config, const RoadGeometry& road, EpisodeRng& rng, EpisodeSpec& spec) {
  const EncounterConfig& en = config.encounter;
  EndingLane ending;
  if (!first_ending_lane(road, ending)) {
    throw InputError("scenario '" + config.scenario.sumocfg +
                     "': encounter.kind lane_end needs a lane that ends along the route, and every lane continues");
  }
  const std::vector<LaneInfo>& layout = *ending.layout;
  const int lane = ending.lane;
  const double end_s = ending.end_s_m;
  const int lanes = static_cast<int>(layout.size());
  const int beside =
      lane + 1 < lanes && road.lane_at(end_s + 1e-6, layout[lane + 1].centre_d_m) >= 0 ? lane + 1 : lane - 1;
  spec.kind = "lane_end";
  spec.lane_end_s_m = end_s;
  spec.ego_lane = lane;
  spec.ego_target_lane = beside;
  spec.target_lane = beside;
  spec.target_target_lane = beside;
  spec.ego_changes_lane = true;
  spec.target_trigger_s = std::numeric_limits<double>::infinity();  // the target keeps its lane
  double distance_m = draw(rng, en.lane_end.distance_m);
  const double limit = layout[static_cast<std::size_t>(beside)].speed_limit_mps;
  spec.ego_speed_mps = draw(rng, en.speed_factor) * layout[static_cast<std::size_t>(lane)].speed_limit_mps;
  // SUMO inserts a vehicle in a lane that ends at a merge only where it can stop before the merge at SUMO's
  // default deceleration (4.5 m/s²): a shorter drawn distance is raised to that, with a margin.
  constexpr double kSumoDecel_mps2 = 4.5;
  constexpr double kStopMargin_m = 20.0;
  distance_m = std::max(distance_m, spec.ego_speed_mps * spec.ego_speed_mps / (2.0 * kSumoDecel_mps2) + kStopMargin_m);
  // The AV starts in its lane's own layout (an acceleration lane: past the join), the target beside it there.
  constexpr double kIntoLayout_m = 20.0;
  const double first_start_m = ending.layout_begin_s_m > 0.0 ? ending.layout_begin_s_m + kIntoLayout_m : 10.0;
  spec.ego_start_s_m = std::max(first_start_m, end_s - distance_m);
  spec.target_speed_mps = draw(rng, en.speed_factor) * limit;
  spec.target_start_s_m = std::max(std::max(5.0, ending.layout_begin_s_m), spec.ego_start_s_m + draw(rng, en.gap_m));
  const double beside_d_m = layout[static_cast<std::size_t>(beside)].centre_d_m;
  // The platoon: half ahead of the target, half behind, bumper gaps = time gap × speed + SUMO's minimum gap.
  const int count = static_cast<int>(draw(rng, en.lane_end.platoon_vehicles));
  constexpr double kMinGap_m = 2.5;
  double ahead = spec.target_start_s_m;
  double behind = spec.target_start_s_m;
  spec.background.clear();
  for (int i = 0; i < count; ++i) {
    EpisodeSpec::Background b;
    b.id = "hdv" + std::to_string(i);
    b.lane = beside;
    b.speed_mps = spec.target_speed_mps;
    const double gap = draw(rng, en.lane_end.time_gap_s) * b.speed_mps + kMinGap_m + config.vehicle.length_m;
    if (i % 2 == 0) {
      ahead += gap;
      b.start_s_m = ahead;
    } else {
      behind -= gap;
      b.start_s_m = behind;
    }
    b.driver = draw_driver(rng, config.driver);
    b.response = draw_response(rng, config.av_response.target_response);
    // The lane at its own place (before an on-ramp's join the through lanes have other indices); none: dropped.
    b.lane = road.lane_at(b.start_s_m, beside_d_m);
    if (b.lane >= 0 && b.start_s_m > 5.0 && b.start_s_m < road.reference.length_m() - 50.0) {
      spec.background.push_back(b);
    }
  }
}

}  // namespace

namespace {

/// The lanes of a swap (neighbours trading lanes) or a merge (both into the lane between them; 3+ lanes).
void draw_lanes(EpisodeRng& rng, const EncounterConfig& en, int lanes, EpisodeSpec& spec) {
  bool merge = en.kind == "merge";
  if (en.kind == "random") {
    merge = rng.unit() < en.merge_probability;
  }
  merge = merge && lanes >= 3;
  spec.kind = merge ? "merge" : "swap";
  if (merge) {
    const int middle = rng.integer(1, lanes - 2);
    const bool ego_right = rng.unit() < 0.5;
    spec.ego_lane = ego_right ? middle - 1 : middle + 1;
    spec.target_lane = ego_right ? middle + 1 : middle - 1;
    spec.ego_target_lane = middle;
    spec.target_target_lane = middle;
  } else {
    const int right = rng.integer(0, lanes - 2);
    const bool ego_right = rng.unit() < 0.5;
    spec.ego_lane = ego_right ? right : right + 1;
    spec.target_lane = ego_right ? right + 1 : right;
    spec.ego_target_lane = spec.target_lane;
    spec.target_target_lane = spec.ego_lane;
  }
}

/// Start positions and speeds of ego and target, their lane-change triggers and drivers.
void draw_start(EpisodeRng& rng, const SimConfig& config, const RoadGeometry& road, EpisodeSpec& spec) {
  const EncounterConfig& en = config.encounter;
  spec.ego_start_s_m = draw(rng, en.start_s_m);
  spec.target_start_s_m = std::max(5.0, spec.ego_start_s_m + draw(rng, en.gap_m));
  spec.ego_speed_mps = draw(rng, en.speed_factor) * road.lanes[static_cast<std::size_t>(spec.ego_lane)].speed_limit_mps;
  spec.target_speed_mps =
      draw(rng, en.speed_factor) * road.lanes[static_cast<std::size_t>(spec.target_lane)].speed_limit_mps;
  spec.ego_trigger_s = draw(rng, en.ego_trigger_s);
  spec.target_trigger_s = draw(rng, en.target_trigger_s);
  spec.lane_change_duration_s = draw(rng, config.driver.lane_change_duration_s);
  spec.ego_driver = draw_driver(rng, config.driver);
  spec.target_driver = draw_driver(rng, config.driver);
  const double target_limit_mps = road.lanes[static_cast<std::size_t>(spec.target_lane)].speed_limit_mps;
  if (en.target_starts_at_desired_speed) {
    spec.target_speed_mps = spec.target_driver.speed_factor * target_limit_mps;
  }
}

/// A "follow" encounter instead (its own stream, so the other draws stay as they are): the target behind
/// the ego in the ego's lane, answering the ego's decisions by car following; the ego's first decision is a
/// lane change to a neighbour lane (a cut-out), the target keeps its lane.
void apply_follow(EpisodeRng& follow_rng, const SimConfig& config, int lanes, EpisodeSpec& spec) {
  const EncounterConfig& en = config.encounter;
  if (!(en.follow_probability > 0.0 && follow_rng.unit() < en.follow_probability)) {
    return;
  }
  spec.kind = "follow";
  spec.target_lane = spec.ego_lane;
  spec.target_target_lane = spec.ego_lane;
  spec.ego_target_lane = spec.ego_lane + (follow_rng.unit() < 0.5 ? -1 : 1);
  if (spec.ego_target_lane < 0 || spec.ego_target_lane >= lanes) {
    spec.ego_target_lane = 2 * spec.ego_lane - spec.ego_target_lane;
  }
  spec.target_speed_mps = spec.ego_speed_mps * draw(follow_rng, en.follow_speed_ratio);
  // SUMO inserts a follower only at a gap from which it can stop behind its leader braking at the leader's
  // own deceleration (Krauss' safe speed at the gap no lower than its departure speed):
  // v τ + v² / 2b − v_l² / 2b_l beyond the minimum gap. A drawn headway below it is drawn again from the
  // episode's stream (so every episode of the config runs), at most a few times, then raised to it.
  const double v = spec.target_speed_mps;
  const double v_l = spec.ego_speed_mps;
  const double insertable_m = v * spec.target_driver.tau_s + v * v / (2.0 * spec.target_driver.decel_mps2) -
                              v_l * v_l / (2.0 * spec.ego_driver.decel_mps2) + kInsertionMargin_m;
  double headway_s = spec.target_driver.tau_s + draw(follow_rng, en.follow_headway_s);
  for (int attempt = 0; attempt < 8 && headway_s * v < insertable_m; ++attempt) {
    headway_s = spec.target_driver.tau_s + draw(follow_rng, en.follow_headway_s);
  }
  const double gap_m = config.vehicle.length_m + 2.5 + std::max(headway_s * v, insertable_m);
  spec.target_start_s_m = std::max(5.0, spec.ego_start_s_m - gap_m);
  spec.target_trigger_s = std::numeric_limits<double>::infinity();  // the target is never asked to change
}

/// A "cut-in" encounter instead (again its own stream): the ego ahead of the target in the adjacent lane,
/// its first decision a lane change into the target's lane; the target keeps its lane and answers by car
/// following and its response profile. Where and how fast the ego ends up in front of the target is what
/// decides the target's future, and it is decided inside the window's future. True if it applies.
bool apply_cut_in(const SimConfig& config, int index, EpisodeSpec& spec) {
  const EncounterConfig& en = config.encounter;
  EpisodeRng cut_in_rng(config.seed ^ 0xD1B54A32D192ED03ULL, static_cast<std::uint64_t>(index));
  if (spec.kind == "follow" || !(en.cut_in_probability > 0.0 && cut_in_rng.unit() < en.cut_in_probability)) {
    return false;
  }
  spec.kind = "cut_in";
  if (std::abs(spec.ego_lane - spec.target_lane) != 1) {
    spec.ego_lane = (spec.ego_lane + spec.target_lane) / 2;  // a merge's lanes are two apart
  }
  spec.ego_target_lane = spec.target_lane;
  spec.target_target_lane = spec.target_lane;
  const double ratio = draw(cut_in_rng, en.cut_in_speed_ratio);
  if (en.target_starts_at_desired_speed) {
    spec.ego_speed_mps = spec.target_speed_mps / ratio;
  } else {
    spec.target_speed_mps = spec.ego_speed_mps * ratio;
  }
  spec.target_start_s_m =
      std::max(5.0, spec.ego_start_s_m - config.vehicle.length_m - draw(cut_in_rng, en.cut_in_gap_m));
  spec.target_trigger_s = std::numeric_limits<double>::infinity();
  return true;
}

/// Background HDVs: background.vehicles, each at most 50 draws for a free place (lane present there, clear
/// of ego and target, spaced from the others).
void place_background(EpisodeRng& rng, const SimConfig& config, const RoadGeometry& road, EpisodeSpec& spec) {
  const EncounterConfig& en = config.encounter;
  const int lanes = static_cast<int>(road.lanes.size());
  const double road_length = road.reference.length_m();
  std::vector<std::pair<int, double>> placed = {{spec.ego_lane, spec.ego_start_s_m},
                                                {spec.target_lane, spec.target_start_s_m}};
  for (const auto& b : spec.background) {  // a lane_end platoon
    placed.emplace_back(b.lane, b.start_s_m);
  }
  const BackgroundConfig& bg = config.background;
  for (int i = 0; i < bg.vehicles; ++i) {
    for (int attempt = 0; attempt < 50; ++attempt) {
      const int lane = rng.integer(0, lanes - 1);
      const double lo = std::max(10.0, spec.ego_start_s_m - bg.span_m);
      const double hi = std::min(road_length - 50.0, spec.ego_start_s_m + bg.span_m);
      if (hi <= lo) {
        break;
      }
      const double s = rng.uniform(lo, hi);
      // The lane must exist there (the layout may change along the route).
      bool ok = lane < static_cast<int>(road.lanes_at(s).size()) &&
                std::abs(s - spec.ego_start_s_m) >= bg.clear_zone_m &&
                std::abs(s - spec.target_start_s_m) >= bg.clear_zone_m;
      for (const auto& [pl, ps] : placed) {
        ok = ok && !(pl == lane && std::abs(ps - s) < bg.min_spacing_m);
      }
      if (!ok) {
        continue;
      }
      EpisodeSpec::Background b;
      b.id = "bg" + std::to_string(i);
      b.lane = lane;
      b.start_s_m = s;
      b.driver = draw_driver(rng, config.driver);
      b.speed_mps = draw(rng, en.speed_factor) * road.lane(s, lane).speed_limit_mps;
      placed.emplace_back(lane, s);
      spec.background.push_back(b);
      break;
    }
  }
}

/// The ego's decisions (its first lane change and the later actions), from the main stream and one of
/// their own: switching one of these options off leaves the rest of the episode as it was.
void draw_ego_decisions(EpisodeRng& rng, EpisodeRng& follow_rng, bool cut_in, const SimConfig& config, int index,
                        EpisodeSpec& spec) {
  const EncounterConfig& en = config.encounter;
  spec.ego_changes_lane = rng.unit() < en.ego_lane_change_probability;
  if (spec.kind == "follow" && follow_rng.unit() >= en.follow_cut_out_probability) {
    spec.ego_changes_lane = false;  // the ego stays ahead of the target
  }
  if (cut_in) {
    spec.ego_changes_lane = true;
  }
  const EgoActionConfig& ea = en.ego_actions;
  EpisodeRng action_rng(config.seed ^ 0x5DEECE66DULL, static_cast<std::uint64_t>(index));
  if (ea.rate_per_s > 0.0) {
    double t = spec.ego_trigger_s;
    for (;;) {
      t += ea.min_gap_s - std::log(1.0 - action_rng.unit()) / ea.rate_per_s;  // exponential waiting times
      if (t > config.scenario.duration_s - 1.0) {
        break;
      }
      EpisodeSpec::EgoAction a;
      a.time_s = t;
      a.lane_change = action_rng.unit() < ea.lane_change_probability;
      a.direction = action_rng.unit() < 0.5 ? -1 : 1;
      a.accel_mps2 = a.direction * draw(action_rng, ea.accel_mps2);
      a.duration_s = draw(action_rng, ea.duration_s);
      spec.ego_actions.push_back(a);
    }
  }
}

/// background.speed_changes: each HDV's held accelerations, in the order of spec.background, from a stream
/// of their own (episodes without them stay as they were).
void draw_speed_changes(const SimConfig& config, int index, EpisodeSpec& spec) {
  const SpeedChangeConfig& sc = config.background.speed_changes;
  if (sc.rate_per_s <= 0.0) {
    return;
  }
  EpisodeRng rng(config.seed ^ 0xD6E8FEB86659FD93ULL, static_cast<std::uint64_t>(index));
  for (auto& b : spec.background) {
    double t = 0.0;
    for (;;) {
      t += sc.min_gap_s - std::log(1.0 - rng.unit()) / sc.rate_per_s;  // exponential waiting times
      if (t > config.scenario.duration_s - 1.0) {
        break;
      }
      EpisodeSpec::Background::SpeedChange c;
      c.time_s = t;
      const bool brake = rng.unit() < sc.brake_probability;
      c.accel_mps2 = (brake ? -1.0 : 1.0) * draw(rng, sc.accel_mps2);
      c.duration_s = draw(rng, sc.duration_s);
      b.speed_changes.push_back(c);
      t += c.duration_s;  // the next change after this one has ended
    }
  }
}

}  // namespace

EpisodeSpec sample_episode(const SimConfig& config, const RoadGeometry& road, int index) {
  EpisodeRng rng(config.seed, static_cast<std::uint64_t>(index));
  const EncounterConfig& en = config.encounter;
  EpisodeSpec spec;
  spec.index = index;
  char name[32];
  std::snprintf(name, sizeof name, "ep%06d", index);
  spec.name = name;
  spec.sumo_seed = static_cast<std::uint32_t>(rng.next() & 0x7fffffffU);
  const int lanes = static_cast<int>(road.lanes.size());
  draw_lanes(rng, en, lanes, spec);
  draw_start(rng, config, road, spec);
  EpisodeRng follow_rng(config.seed ^ 0x9E3779B97F4A7C15ULL, static_cast<std::uint64_t>(index));
  apply_follow(follow_rng, config, lanes, spec);
  const bool cut_in = apply_cut_in(config, index, spec);
  if (en.kind != "lane_end") {  // lane_end places its background around its own encounter (below)
    place_background(rng, config, road, spec);
  }
  // The ego's decisions and the target's disposition, each from a stream of its own.
  draw_ego_decisions(rng, follow_rng, cut_in, config, index, spec);
  const TargetResponseConfig& tr = en.mode == "av_hdv" ? config.av_response.target_response : en.target_response;
  EpisodeRng response_rng(config.seed ^ 0x2545F4914F6CDD1DULL, static_cast<std::uint64_t>(index));
  spec.target_response = draw_response(response_rng, tr);
  if (en.kind == "lane_end") {
    EpisodeRng lane_end_rng(config.seed ^ 0x94D049BB133111EBULL, static_cast<std::uint64_t>(index));
    sample_lane_end(config, road, lane_end_rng, spec);
    // Background traffic besides the platoon, from a stream of its own (configs without it stay as they were).
    EpisodeRng background_rng(config.seed ^ 0x62A9D9ED799705F5ULL, static_cast<std::uint64_t>(index));
    place_background(background_rng, config, road, spec);
  }
  if (config.driver.car_following_model == "EIDM") {  // a stream of its own: Krauss episodes stay as they were
    EpisodeRng reaction_rng(config.seed ^ 0xBF58476D1CE4E5B9ULL, static_cast<std::uint64_t>(index));
    for (EpisodeSpec::Driver* d : {&spec.ego_driver, &spec.target_driver}) {
      d->reaction_s = draw(reaction_rng, config.driver.reaction_s);
    }
    for (auto& b : spec.background) {
      b.driver.reaction_s = draw(reaction_rng, config.driver.reaction_s);
    }
  }
  draw_speed_changes(config, index, spec);
  return spec;
}

std::string episode_routes_xml(const SimConfig& config, int index) {
  const RoadGeometry road = load_road(config);
  const EpisodeSpec spec = sample_episode(config, road, index);
  std::string edges;
  for (const auto& e : route_edges(config)) {
    edges += (edges.empty() ? "" : " ") + e;
  }
  const double length = config.vehicle.length_m;
  std::string xml =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- " + spec.name +
      " of an iaplan run: initial conditions only -->\n<routes>\n    <route id=\"iaplan_route\" edges=\"" + edges +
      "\"/>\n";
  auto vehicle = [&](const std::string& id, const EpisodeSpec::Driver& d, int lane, double s, double speed) {
    char buf[1024];
    char model[96];
    if (config.driver.car_following_model == "EIDM") {
      std::snprintf(model, sizeof model, "carFollowModel=\"EIDM\" treaction=\"%.3f\"", d.reaction_s);
    } else {
      std::snprintf(model, sizeof model, "carFollowModel=\"%s\"", config.driver.car_following_model.c_str());
    }
    std::snprintf(buf, sizeof buf,
                  "    <vType id=\"t_%s\" %s length=\"%.2f\" width=\"%.2f\" minGap=\"2.5\" "
                  "speedFactor=\"%.4f\" "
                  "sigma=\"%.4f\" tau=\"%.4f\" accel=\"%.4f\" decel=\"%.4f\" emergencyDecel=\"9.0\" "
                  "lcAssertive=\"%.4f\" lcCooperative=\"%.4f\"/>\n"
                  "    <vehicle id=\"%s\" type=\"t_%s\" route=\"iaplan_route\" depart=\"0\" departLane=\"%d\" "
                  "departPos=\"%.3f\" departSpeed=\"%.3f\"/>\n",
                  id.c_str(), model, length, config.vehicle.width_m, d.speed_factor, d.sigma, d.tau_s, d.accel_mps2,
                  d.decel_mps2, d.lc_assertive, d.lc_cooperative, id.c_str(), id.c_str(), lane, s + 0.5 * length,
                  speed);
    xml += buf;
  };
  vehicle(kEgoId, spec.ego_driver, spec.ego_lane, spec.ego_start_s_m, spec.ego_speed_mps);
  vehicle(kTargetId, spec.target_driver, spec.target_lane, spec.target_start_s_m, spec.target_speed_mps);
  for (const auto& b : spec.background) {
    vehicle(b.id, b.driver, b.lane, b.start_s_m, b.speed_mps);
  }
  xml += "</routes>\n";
  return xml;
}

}  // namespace iaplan::sim
