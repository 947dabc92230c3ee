#include "iaplan/sim/episode.hpp"

#include "iaplan/common/box.hpp"
#include "iaplan/common/error.hpp"
#include "iaplan/sim/frame.hpp"
#include "sim/rng.hpp"
#include "sim/sumo_session.hpp"

#include <libsumo/libsumo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <map>
#include <set>

namespace iaplan::sim {
namespace {

constexpr const char* kTypeAv = "iaplan_av";
constexpr const char* kTypeHdv = "iaplan_hdv";
constexpr int kHistorySteps = 31;  // 3 s at 0.1 s: enough for 16 samples at 5 Hz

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

std::string format(const char* fmt, double a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, a);
  return buf;
}

// ---- road geometry from the network -------------------------------------------------------------------

std::string resolve_route(const std::string& wanted) {
  const auto routes = libsumo::Route::getIDList();
  if (std::find(routes.begin(), routes.end(), wanted) != routes.end()) {
    return wanted;
  }
  if (routes.empty()) {
    throw InputError("scenario defines no route (expected a route with id '" + wanted + "')");
  }
  return routes.front();
}

RoadGeometry road_from_network(const std::string& route_id) {
  const auto edges = libsumo::Route::getEdges(route_id);
  if (edges.empty()) {
    throw InputError("route '" + route_id + "' has no edges");
  }
  const int lanes = libsumo::Edge::getLaneNumber(edges.front());
  RoadGeometry road;
  double d = 0.0;
  for (int i = 0; i < lanes; ++i) {
    const std::string lane_id = edges.front() + "_" + std::to_string(i);
    LaneInfo info;
    info.index = i;
    info.width_m = libsumo::Lane::getWidth(lane_id);
    info.centre_d_m = d + 0.5 * info.width_m;
    info.speed_limit_mps = libsumo::Lane::getMaxSpeed(lane_id);
    d += info.width_m;
    road.lanes.push_back(info);
  }
  // Lane 0's centre line along the route, shifted right by half its width: the right road edge.
  std::vector<Point2> centre;
  for (const auto& edge : edges) {
    const auto shape = libsumo::Lane::getShape(edge + "_0").value;
    for (const auto& p : shape) {
      if (!centre.empty() && std::hypot(centre.back().x_m - p.x, centre.back().y_m - p.y) < 1e-3) {
        continue;
      }
      centre.push_back({p.x, p.y});
    }
  }
  if (centre.size() < 2) {
    throw InputError("route '" + route_id + "': lane shape has fewer than two points");
  }
  const double half = 0.5 * road.lanes.front().width_m;
  std::vector<Point2> edge_line(centre.size());
  for (std::size_t i = 0; i < centre.size(); ++i) {
    const Point2& a = centre[i == 0 ? 0 : i - 1];
    const Point2& b = centre[i + 1 < centre.size() ? i + 1 : i];
    const double len = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
    const double nx = -(b.y_m - a.y_m) / len;  // left normal
    const double ny = (b.x_m - a.x_m) / len;
    edge_line[i] = {centre[i].x_m - half * nx, centre[i].y_m - half * ny};
  }
  road.reference = ReferenceLine(edge_line);
  return road;
}

// ---- per-vehicle bookkeeping ---------------------------------------------------------------------------

struct Tracked {
  std::string id;
  Role role = Role::kHdv;
  double length_m = 4.5;
  double width_m = 1.8;
  EpisodeSpec::Driver driver;
  double base_min_gap_m = 2.5;
  int relation = 0;  // 0 none, 1 AV is leader, 2 follower, 3 neighbour
  double last_heading = 0.0;
  bool seen = false;
  std::deque<RoadState> history;  // newest last, 0.1 s apart
};

void apply_driver(const std::string& id, const EpisodeSpec::Driver& d) {
  libsumo::Vehicle::setSpeedFactor(id, d.speed_factor);
  libsumo::Vehicle::setImperfection(id, d.sigma);
  libsumo::Vehicle::setTau(id, d.tau_s);
  libsumo::Vehicle::setAccel(id, d.accel_mps2);
  libsumo::Vehicle::setDecel(id, d.decel_mps2);
  libsumo::Vehicle::setParameter(id, "laneChangeModel.lcAssertive", format("%.6f", d.lc_assertive));
  libsumo::Vehicle::setParameter(id, "laneChangeModel.lcCooperative", format("%.6f", d.lc_cooperative));
}

void apply_response(Tracked& v, int relation, const AvResponseProfile& profile) {
  if (relation == v.relation) {
    return;
  }
  v.relation = relation;
  ResponseChange change;  // identity
  if (relation == 1) {
    change = profile.leader;
  } else if (relation == 2) {
    change = profile.follower;
  } else if (relation == 3) {
    change = profile.neighbour;
  }
  libsumo::Vehicle::setTau(v.id, v.driver.tau_s * change.tau_factor);
  libsumo::Vehicle::setMinGap(v.id, std::max(0.0, v.base_min_gap_m + change.min_gap_extra_m));
  libsumo::Vehicle::setParameter(v.id, "laneChangeModel.lcAssertive",
                                 format("%.6f", v.driver.lc_assertive * change.lc_assertive_factor));
  libsumo::Vehicle::setParameter(v.id, "laneChangeModel.lcCooperative",
                                 format("%.6f", std::min(1.0, v.driver.lc_cooperative * change.lc_cooperative_factor)));
}

void add_vehicle(const std::string& id, const std::string& route, const std::string& type, int lane, double centre_s_m,
                 double length_m, double speed_mps) {
  libsumo::Vehicle::add(id, route, type, "now", std::to_string(lane), format("%.3f", centre_s_m + 0.5 * length_m),
                        format("%.3f", speed_mps));
}

RoadState road_state(const RoadGeometry& road, double x, double y, double course_rad, double speed_mps,
                     Frenet* frenet_out) {
  const Frenet f = road.reference.to_frenet({x, y});
  const double rel = course_rad - road.reference.heading_rad(f.s_m);
  if (frenet_out != nullptr) {
    *frenet_out = f;
  }
  return {f.s_m, f.d_m, speed_mps * std::cos(rel), speed_mps * std::sin(rel)};
}

/// 16 samples at 0.2 s from a 0.1 s history (newest last), shifted to the origin arc length.
void fill_history(const std::deque<RoadState>& hist, double origin_s_m, std::array<RoadState, kHistoryPoints>& out,
                  std::array<bool, kHistoryPoints>& valid) {
  const int n = static_cast<int>(hist.size());
  for (int i = 0; i < kHistoryPoints; ++i) {
    const int back = 2 * (kHistoryPoints - 1 - i);  // steps before now
    const int idx = n - 1 - back;
    const bool ok = idx >= 0;
    const RoadState& src = ok ? hist[static_cast<std::size_t>(idx)] : hist.front();
    RoadState st = src;
    st.s_m -= origin_s_m;
    out[static_cast<std::size_t>(i)] = st;
    valid[static_cast<std::size_t>(i)] = ok;
  }
}

struct GeometryCache {
  std::string key;
  RoadGeometry road;
};
GeometryCache& geometry_cache() {
  static GeometryCache cache;
  return cache;
}

void check_scenario_file(const SimConfig& config) {
  if (config.scenario.sumocfg.empty()) {
    throw InputError("no scenario: set scenario.sumocfg in the config or pass --scenario FILE.sumocfg");
  }
  if (!std::filesystem::exists(config.scenario.sumocfg)) {
    throw InputError("scenario file '" + config.scenario.sumocfg + "' does not exist");
  }
}

/// Steps 1–2 of an episode: our vehicle types, the encounter and background vehicles inserted and
/// parameterised, one simulation step so that SUMO has placed them. Throws if SUMO cannot insert the ego
/// or the target; background vehicles SUMO cannot insert are dropped.
std::map<std::string, Tracked> insert_vehicles(const SimConfig& config, const EpisodeSpec& spec, bool av_mode,
                                               const std::string& route) {
  const vehicle::VehicleParams& vp = config.vehicle;
  // 1. Vehicle types of our own, so any scenario with a route works.
  libsumo::VehicleType::copy("DEFAULT_VEHTYPE", kTypeAv);
  libsumo::VehicleType::copy("DEFAULT_VEHTYPE", kTypeHdv);
  for (const char* type : {kTypeAv, kTypeHdv}) {
    libsumo::VehicleType::setLength(type, vp.length_m);
    libsumo::VehicleType::setWidth(type, vp.width_m);
    libsumo::VehicleType::setMinGap(type, 2.5);
    libsumo::VehicleType::setEmergencyDecel(type, 9.0);
    libsumo::VehicleType::setMaxSpeed(type, 70.0);
  }
  libsumo::VehicleType::setColor(kTypeAv, libsumo::TraCIColor(255, 0, 0, 255));

  // 2. Insert the encounter and background vehicles.
  std::map<std::string, Tracked> tracked;
  auto track = [&](const std::string& id, Role role, const EpisodeSpec::Driver& driver) {
    Tracked t;
    t.id = id;
    t.role = role;
    t.length_m = vp.length_m;
    t.width_m = vp.width_m;
    t.driver = driver;
    tracked.emplace(id, t);
  };
  add_vehicle(kEgoId, route, av_mode ? kTypeAv : kTypeHdv, spec.ego_lane, spec.ego_start_s_m, vp.length_m,
              spec.ego_speed_mps);
  if (av_mode) {
    libsumo::Vehicle::setSpeedMode(kEgoId, 0);
    libsumo::Vehicle::setLaneChangeMode(kEgoId, 0);
    track(kEgoId, Role::kAv, {});
  } else {
    apply_driver(kEgoId, spec.ego_driver);
    libsumo::Vehicle::setLaneChangeMode(kEgoId, 512 + 4);
    track(kEgoId, Role::kHdv, spec.ego_driver);
  }
  add_vehicle(kTargetId, route, kTypeHdv, spec.target_lane, spec.target_start_s_m, vp.length_m, spec.target_speed_mps);
  apply_driver(kTargetId, spec.target_driver);
  // Cooperative changes only, TraCI requests executed when SUMO judges them safe, speed adapted to find a gap.
  libsumo::Vehicle::setLaneChangeMode(kTargetId, 512 + 4);
  track(kTargetId, Role::kHdv, spec.target_driver);
  for (const auto& b : spec.background) {
    add_vehicle(b.id, route, kTypeHdv, b.lane, b.start_s_m, vp.length_m, b.speed_mps);
    apply_driver(b.id, b.driver);
    libsumo::Vehicle::setColor(b.id, libsumo::TraCIColor(160, 160, 160, 255));
    track(b.id, Role::kBackground, b.driver);
  }
  libsumo::Simulation::step();
  {
    const auto present = libsumo::Vehicle::getIDList();
    const std::set<std::string> ids(present.begin(), present.end());
    for (const char* id : {kEgoId, kTargetId}) {
      if (ids.count(id) == 0) {
        throw std::runtime_error(std::string("SUMO could not insert '") + id + "' at its start position");
      }
    }
    for (const auto& b : spec.background) {  // blocked background vehicles are dropped, not fatal
      if (ids.count(b.id) == 0) {
        libsumo::Vehicle::remove(b.id);
        tracked.erase(b.id);
      }
    }
    for (auto& [id, t] : tracked) {
      t.base_min_gap_m = libsumo::Vehicle::getMinGap(id);
    }
  }

  return tracked;
}

}  // namespace

std::string sumo_version() {
  const auto v = libsumo::Simulation::getVersion();
  std::string text = v.second;
  const auto pos = text.rfind(' ');
  return pos == std::string::npos ? text : text.substr(pos + 1);
}

RoadGeometry load_road(const SimConfig& config) {
  check_scenario_file(config);
  auto& cache = geometry_cache();
  const std::string key = config.scenario.sumocfg + "#" + config.scenario.route_id;
  if (cache.key == key) {
    return cache.road;
  }
  try {
    SumoSession session(sumo_arguments(config.scenario.sumocfg, config.scenario.step_length_s, 0, 3.0, 1.0, ""));
    cache.road = road_from_network(resolve_route(config.scenario.route_id));
  } catch (const InputError& e) {
    throw InputError("scenario '" + config.scenario.sumocfg + "': " + e.what());
  } catch (const std::exception& e) {
    throw InputError("scenario '" + config.scenario.sumocfg + "' cannot be loaded by SUMO: " + e.what());
  }
  if (cache.road.lanes.size() < 2) {
    throw InputError("scenario '" + config.scenario.sumocfg + "': the route's road has " +
                     std::to_string(cache.road.lanes.size()) +
                     " lane(s); the lane-exchange encounter needs at least 2");
  }
  cache.key = key;
  return cache.road;
}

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

  const double road_length = road.reference.length_m();
  std::vector<std::pair<int, double>> placed = {{spec.ego_lane, spec.ego_start_s_m},
                                                {spec.target_lane, spec.target_start_s_m}};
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
      bool ok =
          std::abs(s - spec.ego_start_s_m) >= bg.clear_zone_m && std::abs(s - spec.target_start_s_m) >= bg.clear_zone_m;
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
      b.speed_mps = draw(rng, en.speed_factor) * road.lanes[static_cast<std::size_t>(lane)].speed_limit_mps;
      placed.emplace_back(lane, s);
      spec.background.push_back(b);
      break;
    }
  }
  return spec;
}

EpisodeResult run_episode(const SimConfig& config, int index, AvPolicy* policy, const std::string& fcd_path) {
  const RoadGeometry road = load_road(config);
  EpisodeResult result;
  result.road = road;
  result.spec = sample_episode(config, road, index);
  const EpisodeSpec& spec = result.spec;
  const bool av_mode = config.encounter.mode == "av_hdv";
  const double dt = config.scenario.step_length_s;
  const vehicle::VehicleParams& vp = config.vehicle;

  std::unique_ptr<AvPolicy> scripted;
  if (av_mode && policy == nullptr) {
    scripted = std::make_unique<ScriptedLaneChangePolicy>(config.scripted_policy, vp);
    policy = scripted.get();
  }
  if (policy != nullptr) {
    policy->reset();
  }

  try {
    SumoSession session(sumo_arguments(config.scenario.sumocfg, dt, spec.sumo_seed, spec.lane_change_duration_s,
                                       config.scenario.duration_s + 1.0, fcd_path));
    const std::string route = resolve_route(config.scenario.route_id);

    std::map<std::string, Tracked> tracked = insert_vehicles(config, spec, av_mode, route);

    // 3. The AV's plant starts where SUMO inserted it.
    vehicle::State av;
    if (av_mode) {
      const auto p = libsumo::Vehicle::getPosition(kEgoId);
      const PoseWorld pose = from_sumo({p.x, p.y, libsumo::Vehicle::getAngle(kEgoId)}, vp.length_m);
      av.x_m = pose.x_m;
      av.y_m = pose.y_m;
      av.yaw_rad = pose.heading_rad;
      av.vx_mps = libsumo::Vehicle::getSpeed(kEgoId);
    }
    double av_ax = 0.0;
    AvDiagnostics diagnostics;

    bool target_requested = false;
    double target_request_until = 0.0;
    bool ego_requested = false;
    double ego_request_until = 0.0;
    // One event per vehicle pair (SUMO repeats its records while boxes overlap), marked by who saw it.
    std::map<std::pair<std::string, std::string>, std::size_t> collision_index;
    auto record_collision = [&](const std::string& a, const std::string& b, double time_s, bool by_boxes) {
      const auto [first, second] = std::minmax(a, b);
      const auto [it, inserted] = collision_index.emplace(std::make_pair(first, second), result.collisions.size());
      if (inserted) {
        result.collisions.push_back({time_s, first, second, false, false});
      }
      CollisionEvent& event = result.collisions[it->second];
      (by_boxes ? event.seen_by_boxes : event.seen_by_sumo) = true;
    };

    // 4. Step loop: observe, decide, integrate, push, step, check, log.
    while (true) {
      const double t = libsumo::Simulation::getTime();
      const auto ids = libsumo::Vehicle::getIDList();
      const std::set<std::string> present(ids.begin(), ids.end());
      if (present.count(kEgoId) == 0 || present.count(kTargetId) == 0) {
        break;  // an encounter vehicle reached the end of the route
      }
      std::map<std::string, OtherVehicle> observed;
      for (const auto& id : ids) {
        auto it = tracked.find(id);
        if (it == tracked.end()) {
          continue;
        }
        Tracked& tv = it->second;
        OtherVehicle o;
        o.id = id;
        o.length_m = tv.length_m;
        o.width_m = tv.width_m;
        o.is_target = id == kTargetId;
        if (av_mode && id == kEgoId) {
          o.x_m = av.x_m;
          o.y_m = av.y_m;
          o.heading_rad = av.yaw_rad;
          o.speed_mps = std::hypot(av.vx_mps, av.vy_mps);
          o.accel_mps2 = av_ax;
        } else {
          const auto p = libsumo::Vehicle::getPosition(id);
          const PoseWorld pose = from_sumo({p.x, p.y, libsumo::Vehicle::getAngle(id)}, tv.length_m);
          o.x_m = pose.x_m;
          o.y_m = pose.y_m;
          o.heading_rad = pose.heading_rad;
          o.speed_mps = libsumo::Vehicle::getSpeed(id);
          o.accel_mps2 = from_sumo_value(libsumo::Vehicle::getAcceleration(id)).value_or(0.0);
        }
        o.lane_index = libsumo::Vehicle::getLaneIndex(id);
        const double course =
            (av_mode && id == kEgoId) ? av.yaw_rad + std::atan2(av.vy_mps, std::max(av.vx_mps, 0.1)) : o.heading_rad;
        const RoadState rs = road_state(road, o.x_m, o.y_m, course, o.speed_mps, &o.frenet);
        tv.history.push_back(rs);
        if (tv.history.size() > kHistorySteps) {
          tv.history.pop_front();
        }
        observed.emplace(id, o);
      }
      const OtherVehicle& ego_obs = observed.at(kEgoId);
      const OtherVehicle& target_obs = observed.at(kTargetId);

      // Log every vehicle at time t.
      for (const auto& [id, o] : observed) {
        Tracked& tv = tracked.at(id);
        VehicleRecord r;
        r.time_s = t;
        r.vehicle_id = id;
        r.role = tv.role;
        r.x_m = o.x_m;
        r.y_m = o.y_m;
        r.heading_rad = o.heading_rad;
        r.lane_index = o.lane_index;
        r.length_m = o.length_m;
        r.width_m = o.width_m;
        r.ax_mps2 = o.accel_mps2;
        if (av_mode && id == kEgoId) {
          r.vx_mps = av.vx_mps;
          r.vy_mps = av.vy_mps;
          r.yaw_rate_radps = av.yaw_rate_radps;
          r.selected_candidate = diagnostics.selected_candidate;
          r.feasible_candidates = diagnostics.feasible_candidates;
          r.mpc_status = diagnostics.mpc_status;
          r.solve_time_s = diagnostics.solve_time_s;
        } else {
          r.vx_mps = o.speed_mps;
          r.yaw_rate_radps = tv.seen ? std::remainder(o.heading_rad - tv.last_heading, 2.0 * M_PI) / dt : 0.0;
        }
        tv.last_heading = o.heading_rad;
        tv.seen = true;
        result.rows.push_back(r);
      }

      // Collisions and proximity: our boxes every step; SUMO's list as a cross-check.
      std::vector<std::pair<std::string, OrientedBox>> boxes;
      boxes.reserve(observed.size());
      for (const auto& [id, o] : observed) {
        boxes.push_back({id, {o.x_m, o.y_m, o.heading_rad, o.length_m, o.width_m}});
      }
      for (std::size_t i = 0; i < boxes.size(); ++i) {
        for (std::size_t j = i + 1; j < boxes.size(); ++j) {
          const bool pair_is_encounter = (boxes[i].first == kEgoId && boxes[j].first == kTargetId) ||
                                         (boxes[i].first == kTargetId && boxes[j].first == kEgoId);
          if (pair_is_encounter) {
            result.min_distance_m = std::min(result.min_distance_m, box_distance_m(boxes[i].second, boxes[j].second));
          }
          const OrientedBox& a = boxes[i].second;
          const OrientedBox& b = boxes[j].second;
          // Boxes whose circumscribed circles are apart cannot overlap: skip the exact test.
          const double reach = 0.5 * (std::hypot(a.length_m, a.width_m) + std::hypot(b.length_m, b.width_m));
          if (std::abs(a.x_m - b.x_m) > reach || std::abs(a.y_m - b.y_m) > reach) {
            continue;
          }
          if (boxes_overlap(a, b)) {
            record_collision(boxes[i].first, boxes[j].first, t, true);
          }
        }
      }
      for (const auto& c : libsumo::Simulation::getCollisions()) {
        record_collision(c.collider, c.victim, t, false);
      }

      // Lane-change progress.
      if (!result.target_lane_change_done && target_obs.lane_index == spec.target_target_lane) {
        result.target_lane_change_done = true;
        result.target_lane_change_time_s = t;
      }
      if (!result.ego_lane_change_done && ego_obs.lane_index == spec.ego_target_lane &&
          std::abs(ego_obs.frenet.d_m - road.lanes[static_cast<std::size_t>(spec.ego_target_lane)].centre_d_m) < 0.5) {
        result.ego_lane_change_done = true;
      }
      result.simulated_s = t;
      if (t >= config.scenario.duration_s - 1e-9) {
        break;
      }

      // Scenario triggers: SUMO executes the lane change when it judges it safe.
      if (t >= spec.target_trigger_s && !result.target_lane_change_done &&
          (!target_requested || t >= target_request_until)) {
        libsumo::Vehicle::changeLane(kTargetId, spec.target_target_lane, config.encounter.lane_change_request_s);
        target_requested = true;
        target_request_until = t + config.encounter.lane_change_request_s;
      }
      if (!av_mode && t >= spec.ego_trigger_s && !result.ego_lane_change_done &&
          (!ego_requested || t >= ego_request_until)) {
        libsumo::Vehicle::changeLane(kEgoId, spec.ego_target_lane, config.encounter.lane_change_request_s);
        ego_requested = true;
        ego_request_until = t + config.encounter.lane_change_request_s;
      }

      if (av_mode) {
        // AV response profile: HDVs respond to the AV differently than to other HDVs.
        if (config.av_response.enabled) {
          for (auto& [id, tv] : tracked) {
            if (tv.role == Role::kAv || observed.count(id) == 0) {
              continue;
            }
            const OtherVehicle& h = observed.at(id);
            const double ds = ego_obs.frenet.s_m - h.frenet.s_m;
            int relation = 0;
            if (std::abs(ds) <= config.av_response.range_m) {
              const int wanted_lane = (id == kTargetId && target_requested && !result.target_lane_change_done)
                                          ? spec.target_target_lane
                                          : -100;
              if (ego_obs.lane_index == h.lane_index) {
                relation = ds > 0.0 ? 1 : 2;
              } else if (ego_obs.lane_index == wanted_lane ||
                         (id != kTargetId && std::abs(ego_obs.lane_index - h.lane_index) == 1)) {
                relation = 3;
              }
            }
            apply_response(tv, relation, config.av_response);
          }
        }

        // The AV: observation → policy → plant → SUMO (pose for t + dt, applied by this step).
        AvObservation obs;
        obs.time_s = t;
        obs.av = av;
        obs.av_frenet = ego_obs.frenet;
        obs.av_lane = road.lane_at(ego_obs.frenet.d_m);
        obs.target_lane = spec.ego_target_lane;
        obs.lane_change_requested = t >= spec.ego_trigger_s;
        obs.road = &road;
        obs.step_s = dt;
        for (const auto& [id, o] : observed) {
          if (id != kEgoId) {
            obs.others.push_back(o);
          }
        }
        const double origin = ego_obs.frenet.s_m;
        fill_history(tracked.at(kEgoId).history, origin, obs.scene.av_history, obs.scene.av_history_valid);
        fill_history(tracked.at(kTargetId).history, origin, obs.scene.hdv_history, obs.scene.hdv_history_valid);
        obs.scene.road = road.samples(std::min(ego_obs.frenet.s_m, target_obs.frenet.s_m) - kRoadBehind_m, origin,
                                      road.lane_at(target_obs.frenet.d_m));
        const AvCommand cmd = policy->step(obs);
        diagnostics = cmd.diagnostics;
        if (cmd.diagnostics.fallback) {
          ++result.fallbacks;
        }
        const double vx_before = av.vx_mps;
        av = vehicle::step_plant(av, cmd.input, dt, vp);
        av_ax = (av.vx_mps - vx_before) / dt;
        const PoseSumo target_pose = to_sumo({av.x_m, av.y_m, av.yaw_rad}, vp.length_m);
        libsumo::Vehicle::moveToXY(kEgoId, "", -1, target_pose.front_x_m, target_pose.front_y_m, target_pose.angle_deg,
                                   2);
        libsumo::Vehicle::setSpeed(kEgoId, std::max(0.0, av.vx_mps));
      }

      libsumo::Simulation::step();

      if (av_mode) {
        // The AV must stay mapped onto a lane of the road (keepRoute=2 does not enforce it).
        const auto after = libsumo::Vehicle::getIDList();
        if (std::find(after.begin(), after.end(), kEgoId) == after.end()) {
          break;
        }
        const std::string lane_id = libsumo::Vehicle::getLaneID(kEgoId);
        const Frenet f = road.reference.to_frenet({av.x_m, av.y_m});
        if (lane_id.empty() || libsumo::Vehicle::getLaneIndex(kEgoId) < 0 || road.lane_at(f.d_m) < 0) {
          char msg[160];
          std::snprintf(msg, sizeof msg, "AV maps to no lane at t=%.1f s (x=%.2f m, y=%.2f m, d=%.2f m)",
                        libsumo::Simulation::getTime(), av.x_m, av.y_m, f.d_m);
          throw std::runtime_error(msg);
        }
        const auto p = libsumo::Vehicle::getPosition(kEgoId);
        const PoseWorld reported = from_sumo({p.x, p.y, libsumo::Vehicle::getAngle(kEgoId)}, vp.length_m);
        result.max_av_pose_error_m =
            std::max(result.max_av_pose_error_m, std::hypot(reported.x_m - av.x_m, reported.y_m - av.y_m));
      }
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    result.status = EpisodeStatus::kFailed;
    result.reason = e.what();
  }
  return result;
}

int run_bare_episode(const SimConfig& config, int index) {
  const RoadGeometry road = load_road(config);
  const EpisodeSpec spec = sample_episode(config, road, index);
  SumoSession session(sumo_arguments(config.scenario.sumocfg, config.scenario.step_length_s, spec.sumo_seed,
                                     spec.lane_change_duration_s, config.scenario.duration_s + 1.0, ""));
  const std::string route = resolve_route(config.scenario.route_id);
  insert_vehicles(config, spec, false, route);
  int steps = 1;
  bool requested = false;
  while (libsumo::Simulation::getTime() < config.scenario.duration_s - 1e-9) {
    const double t = libsumo::Simulation::getTime();
    if (!requested && t >= std::min(spec.ego_trigger_s, spec.target_trigger_s)) {
      libsumo::Vehicle::changeLane(kTargetId, spec.target_target_lane, config.encounter.lane_change_request_s);
      libsumo::Vehicle::changeLane(kEgoId, spec.ego_target_lane, config.encounter.lane_change_request_s);
      requested = true;
    }
    libsumo::Simulation::step();
    ++steps;
  }
  return steps;
}

std::string episode_routes_xml(const SimConfig& config, int index) {
  const RoadGeometry road = load_road(config);
  const EpisodeSpec spec = sample_episode(config, road, index);
  std::string route_edges;
  {
    SumoSession session(sumo_arguments(config.scenario.sumocfg, config.scenario.step_length_s, 0, 3.0, 1.0, ""));
    for (const auto& e : libsumo::Route::getEdges(resolve_route(config.scenario.route_id))) {
      route_edges += (route_edges.empty() ? "" : " ") + e;
    }
  }
  const double length = config.vehicle.length_m;
  std::string xml =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- " + spec.name +
      " of an iaplan run: initial conditions only -->\n<routes>\n    <route id=\"iaplan_route\" edges=\"" +
      route_edges + "\"/>\n";
  auto vehicle = [&](const std::string& id, const EpisodeSpec::Driver& d, int lane, double s, double speed) {
    char buf[1024];
    std::snprintf(buf, sizeof buf,
                  "    <vType id=\"t_%s\" length=\"%.2f\" width=\"%.2f\" minGap=\"2.5\" speedFactor=\"%.4f\" "
                  "sigma=\"%.4f\" tau=\"%.4f\" accel=\"%.4f\" decel=\"%.4f\" emergencyDecel=\"9.0\" "
                  "lcAssertive=\"%.4f\" lcCooperative=\"%.4f\"/>\n"
                  "    <vehicle id=\"%s\" type=\"t_%s\" route=\"iaplan_route\" depart=\"0\" departLane=\"%d\" "
                  "departPos=\"%.3f\" departSpeed=\"%.3f\"/>\n",
                  id.c_str(), length, config.vehicle.width_m, d.speed_factor, d.sigma, d.tau_s, d.accel_mps2,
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
