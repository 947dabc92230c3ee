#include "sim/sumo_world.hpp"

#include "iaplan/sim/frame.hpp"
#include "sim/road_network.hpp"

#include <libsumo/libsumo.h>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>

namespace iaplan::sim {
namespace {

constexpr const char* kTypeAv = "iaplan_av";
constexpr const char* kTypeHdv = "iaplan_hdv";
constexpr std::size_t kHistorySteps = 31;  // 3 s at 0.1 s: enough for 16 samples at 5 Hz
// SUMO 1.15 maps a vehicle moved onto a junction's internal lane shorter than this onto no lane (push_av).
constexpr double kShortJunction_m = 1.0;

bool has_short_junctions() {
  for (const std::string& lane : libsumo::Lane::getIDList()) {
    if (!lane.empty() && lane[0] == ':' && libsumo::Lane::getLength(lane) < kShortJunction_m) {
      return true;
    }
  }
  return false;
}

std::string format(const char* fmt, double a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, a);
  return buf;
}

void apply_driver(const std::string& id, const EpisodeSpec::Driver& d) {
  libsumo::Vehicle::setSpeedFactor(id, d.speed_factor);
  libsumo::Vehicle::setImperfection(id, d.sigma);
  libsumo::Vehicle::setTau(id, d.tau_s);
  libsumo::Vehicle::setAccel(id, d.accel_mps2);
  libsumo::Vehicle::setDecel(id, d.decel_mps2);
  libsumo::Vehicle::setParameter(id, "laneChangeModel.lcAssertive", format("%.6f", d.lc_assertive));
  libsumo::Vehicle::setParameter(id, "laneChangeModel.lcCooperative", format("%.6f", d.lc_cooperative));
}

void add_vehicle(const std::string& id, const std::string& route, const std::string& type, int lane, double centre_s_m,
                 double length_m, double speed_mps) {
  libsumo::Vehicle::add(id, route, type, "now", std::to_string(lane), format("%.3f", centre_s_m + 0.5 * length_m),
                        format("%.3f", speed_mps));
}

// A vehicle to insert: its route, type, lane index at its place, centre arc length and speed.
struct Departure {
  std::string id;
  std::string route;
  std::string type;
  int lane = 0;
  double centre_s_m = 0.0;
  double length_m = 4.5;
  double speed_mps = 0.0;
};

// A vehicle starting beyond the route's first edge departs from its own edge on a route from there on (SUMO's
// departPos is a position on the first edge of the vehicle's route). One starting on an edge of the road frame
// that is not on the route (the through lanes upstream of an on-ramp's join) departs on SUMO's route from that
// edge to the route's last. Inside a junction (SUMO's internal lanes take no departures) it starts just past it.
void place_vehicle(const RoadGeometry& road, const std::vector<std::string>& edges, Departure v) {
  constexpr double kJunctionStep_m = 5.0;
  libsumo::TraCIRoadPosition at;
  for (int k = 0; k < 5; ++k, v.centre_s_m += kJunctionStep_m) {
    const Point2 xy = road.reference.to_world(v.centre_s_m, road.lane(v.centre_s_m, v.lane).centre_d_m);
    at = libsumo::Simulation::convertRoad(xy.x_m, xy.y_m);
    if (at.edgeID.empty() || at.edgeID[0] != ':') {
      break;
    }
  }
  const auto from = std::find(edges.begin(), edges.end(), at.edgeID);
  std::vector<std::string> sub;
  if (from != edges.end() && from != edges.begin()) {
    sub.assign(from, edges.end());
  } else if (from == edges.end() && !at.edgeID.empty() && at.edgeID[0] != ':') {
    sub = libsumo::Simulation::findRoute(at.edgeID, edges.back()).edges;
  }
  if (sub.empty()) {
    add_vehicle(v.id, v.route, v.type, v.lane, v.centre_s_m, v.length_m, v.speed_mps);
    return;
  }
  const std::string sub_route = v.route + "@" + at.edgeID;
  const auto known = libsumo::Route::getIDList();
  if (std::find(known.begin(), known.end(), sub_route) == known.end()) {
    libsumo::Route::add(sub_route, sub);
  }
  add_vehicle(v.id, sub_route, v.type, at.laneIndex, at.pos, v.length_m, v.speed_mps);
}

bool eidm(const SimConfig& config) { return config.driver.car_following_model == "EIDM"; }

std::string hdv_type(const SimConfig& config, const std::string& id) {
  return eidm(config) ? std::string(kTypeHdv) + "_" + id : std::string(kTypeHdv);
}

/// The episode's SUMO-driven HDVs (the ego too when it is one) with their drivers.
std::vector<std::pair<std::string, const EpisodeSpec::Driver*>> sumo_hdvs(const EpisodeSpec& spec, EgoDriver ego) {
  std::vector<std::pair<std::string, const EpisodeSpec::Driver*>> hdvs;
  if (ego == EgoDriver::kSumoHdv) {
    hdvs.emplace_back(kEgoId, &spec.ego_driver);
  }
  hdvs.emplace_back(kTargetId, &spec.target_driver);
  for (const auto& b : spec.background) {
    hdvs.emplace_back(b.id, &b.driver);
  }
  return hdvs;
}

/// EIDM: a vehicle type per SUMO-driven HDV of the episode with its drawn reaction time (a type's
/// car-following parameters cannot be set through libsumo), written where SUMO loads it as an additional
/// file. Krauss: no file.
std::string write_hdv_types(const SimConfig& config, const EpisodeSpec& spec, EgoDriver ego) {
  if (!eidm(config)) {
    return "";
  }
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() /
      ("iaplan_types_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".add.xml");
  std::ofstream out(path);
  out << "<additional>\n";
  for (const auto& [id, driver] : sumo_hdvs(spec, ego)) {
    out << "    <vType id=\"" << hdv_type(config, id) << "\" carFollowModel=\"EIDM\" treaction=\""
        << format("%.3f", driver->reaction_s) << "\"/>\n";
  }
  out << "</additional>\n";
  out.close();
  if (!out) {
    throw std::runtime_error("cannot write the episode's vehicle types to " + path.string());
  }
  return path.string();
}

RoadState road_state(const RoadGeometry& road, double x, double y, double course_rad, double speed_mps,
                     Frenet* frenet_out) {
  const Frenet f = road.reference.to_frenet({x, y});
  const double rel = course_rad - road.reference.heading_rad(f.s_m);
  *frenet_out = f;
  return {f.s_m, f.d_m, speed_mps * std::cos(rel), speed_mps * std::sin(rel)};
}

PoseWorld sumo_pose(const std::string& id, double length_m) {
  const auto p = libsumo::Vehicle::getPosition(id);
  return from_sumo({p.x, p.y, libsumo::Vehicle::getAngle(id)}, length_m);
}

}  // namespace

EgoDriver ego_driver(const SimConfig& config) {
  if (config.encounter.mode != "av_hdv") {
    return EgoDriver::kSumoHdv;
  }
  return config.encounter.av_driver == "sumo" ? EgoDriver::kSumoAv : EgoDriver::kPlantAv;
}

SumoWorld::SumoWorld(const SimConfig& config, const EpisodeSpec& spec, const RoadGeometry& road, EgoDriver ego,
                     const std::string& fcd_path)
    : config_(config),
      spec_(spec),
      road_(road),
      ego_(ego),
      hdv_types_(write_hdv_types(config, spec, ego)),
      session_(sumo_arguments(config.scenario.sumocfg, config.scenario.step_length_s, spec.sumo_seed,
                              spec.lane_change_duration_s, config.scenario.duration_s + 1.0, fcd_path,
                              config.driver.car_following_model, hdv_types_.path)),
      route_(resolve_route(config.scenario.route_id)),
      short_junctions_(has_short_junctions()) {
  hdv_types_.remove();  // SUMO has read it
  insert_vehicles();
}

void SumoWorld::TypeFile::remove() {
  if (!path.empty()) {
    std::error_code ignored;
    std::filesystem::remove(path, ignored);
    path.clear();
  }
}

void SumoWorld::insert_vehicles() {
  const vehicle::VehicleParams& vp = config_.vehicle;
  // 1. Vehicle types of our own, so any scenario with a route works.
  libsumo::VehicleType::copy("DEFAULT_VEHTYPE", kTypeAv);
  libsumo::VehicleType::copy("DEFAULT_VEHTYPE", kTypeHdv);
  std::vector<std::string> types = {kTypeAv, kTypeHdv};
  if (eidm(config_)) {  // the HDVs' own types, loaded from hdv_types_
    for (const auto& hdv : sumo_hdvs(spec_, ego_)) {
      types.push_back(hdv_type(config_, hdv.first));
    }
  }
  for (const std::string& type : types) {
    libsumo::VehicleType::setLength(type, vp.length_m);
    libsumo::VehicleType::setWidth(type, vp.width_m);
    libsumo::VehicleType::setMinGap(type, 2.5);
    libsumo::VehicleType::setEmergencyDecel(type, 9.0);
    libsumo::VehicleType::setMaxSpeed(type, 70.0);
  }
  libsumo::VehicleType::setColor(kTypeAv, libsumo::TraCIColor(255, 0, 0, 255));

  // 2. The encounter and background vehicles.
  auto track = [&](const std::string& id, Role role, const EpisodeSpec::Driver& driver) {
    TrackedVehicle t;
    t.id = id;
    t.role = role;
    t.length_m = vp.length_m;
    t.width_m = vp.width_m;
    t.driver = driver;
    tracked_.emplace(id, t);
  };
  const auto edges = libsumo::Route::getEdges(route_);
  auto place = [&](const std::string& id, const std::string& route, const std::string& type, int lane,
                   double centre_s_m, double length_m, double speed_mps) {
    place_vehicle(road_, edges, {id, route, type, lane, centre_s_m, length_m, speed_mps});
  };
  place(kEgoId, route_, ego_ == EgoDriver::kSumoHdv ? hdv_type(config_, kEgoId) : kTypeAv, spec_.ego_lane,
        spec_.ego_start_s_m, vp.length_m, spec_.ego_speed_mps);
  if (ego_ == EgoDriver::kPlantAv) {
    libsumo::Vehicle::setSpeedMode(kEgoId, 0);
    libsumo::Vehicle::setLaneChangeMode(kEgoId, 0);
    track(kEgoId, Role::kAv, {});
  } else {
    apply_driver(kEgoId, spec_.ego_driver);
    libsumo::Vehicle::setLaneChangeMode(kEgoId, 512 + 4);
    track(kEgoId, ego_ == EgoDriver::kSumoAv ? Role::kAv : Role::kHdv, spec_.ego_driver);
  }
  place(kTargetId, route_, hdv_type(config_, kTargetId), spec_.target_lane, spec_.target_start_s_m, vp.length_m,
        spec_.target_speed_mps);
  apply_driver(kTargetId, spec_.target_driver);
  // Cooperative changes only, TraCI requests executed when SUMO judges them safe, speed adapted to find a gap.
  libsumo::Vehicle::setLaneChangeMode(kTargetId, 512 + 4);
  track(kTargetId, Role::kHdv, spec_.target_driver);
  for (const auto& b : spec_.background) {
    place(b.id, route_, hdv_type(config_, b.id), b.lane, b.start_s_m, vp.length_m, b.speed_mps);
    apply_driver(b.id, b.driver);
    libsumo::Vehicle::setColor(b.id, libsumo::TraCIColor(160, 160, 160, 255));
    track(b.id, Role::kBackground, b.driver);
  }
  libsumo::Simulation::step();

  check_inserted();
}

// The encounter vehicles must be in; blocked background vehicles are dropped, not fatal.
void SumoWorld::check_inserted() {
  const auto present = libsumo::Vehicle::getIDList();
  const std::set<std::string> ids(present.begin(), present.end());
  for (const char* id : {kEgoId, kTargetId}) {
    if (ids.count(id) == 0) {
      throw std::runtime_error(std::string("SUMO could not insert '") + id + "' at its start position");
    }
  }
  // SUMO keeps a vehicle it could not insert yet in its queue, and discards one it never can (a departure
  // position beyond its lane, or one it could not stop from before the lane's end).
  const auto pending_list = libsumo::Simulation::getPendingVehicles();
  const std::set<std::string> pending(pending_list.begin(), pending_list.end());
  for (const auto& b : spec_.background) {
    if (ids.count(b.id) == 0) {
      if (pending.count(b.id) != 0) {
        libsumo::Vehicle::remove(b.id);
      }
      tracked_.erase(b.id);
    }
  }
  for (auto& [id, t] : tracked_) {
    t.base_min_gap_m = libsumo::Vehicle::getMinGap(id);
  }
}

bool SumoWorld::encounter_present() const { return present(kEgoId) && present(kTargetId); }

bool SumoWorld::present(const std::string& id) const {
  const auto ids = libsumo::Vehicle::getIDList();
  return std::find(ids.begin(), ids.end(), id) != ids.end();
}

double SumoWorld::time_s() const { return libsumo::Simulation::getTime(); }

vehicle::State SumoWorld::inserted_av_state() const {
  vehicle::State av;
  const PoseWorld pose = sumo_pose(kEgoId, config_.vehicle.length_m);
  av.x_m = pose.x_m;
  av.y_m = pose.y_m;
  av.yaw_rad = pose.heading_rad;
  av.vx_mps = libsumo::Vehicle::getSpeed(kEgoId);
  return av;
}

Snapshot SumoWorld::observe(const vehicle::State& av, double av_accel_mps2) {
  Snapshot snap;
  snap.time_s = libsumo::Simulation::getTime();
  for (const auto& id : libsumo::Vehicle::getIDList()) {
    auto it = tracked_.find(id);
    if (it == tracked_.end()) {
      continue;
    }
    TrackedVehicle& tv = it->second;
    const bool is_av = ego_ == EgoDriver::kPlantAv && id == kEgoId;
    OtherVehicle o;
    o.id = id;
    o.length_m = tv.length_m;
    o.width_m = tv.width_m;
    o.is_target = id == kTargetId;
    double course = 0.0;
    if (is_av) {
      o.x_m = av.x_m;
      o.y_m = av.y_m;
      o.heading_rad = av.yaw_rad;
      o.speed_mps = std::hypot(av.vx_mps, av.vy_mps);
      o.accel_mps2 = av_accel_mps2;
      course = av.yaw_rad + std::atan2(av.vy_mps, std::max(av.vx_mps, 0.1));
    } else {
      const PoseWorld pose = sumo_pose(id, tv.length_m);
      o.x_m = pose.x_m;
      o.y_m = pose.y_m;
      o.heading_rad = pose.heading_rad;
      o.speed_mps = libsumo::Vehicle::getSpeed(id);
      o.accel_mps2 = from_sumo_value(libsumo::Vehicle::getAcceleration(id)).value_or(0.0);
      course = o.heading_rad;
    }
    o.lane_index = libsumo::Vehicle::getLaneIndex(id);
    tv.history.push_back(road_state(road_, o.x_m, o.y_m, course, o.speed_mps, &o.frenet));
    if (tv.history.size() > kHistorySteps) {
      tv.history.pop_front();
    }
    snap.vehicles.emplace(id, o);
  }
  return snap;
}

std::vector<std::pair<std::string, std::string>> SumoWorld::sumo_collisions() const {
  std::vector<std::pair<std::string, std::string>> pairs;
  for (const auto& c : libsumo::Simulation::getCollisions()) {
    pairs.emplace_back(c.collider, c.victim);
  }
  return pairs;
}

void SumoWorld::request_lane_change(const std::string& id, int lane, double duration_s) {
  libsumo::Vehicle::changeLane(id, lane, duration_s);
}

void SumoWorld::set_relation(const std::string& id, AvRelation relation) {
  TrackedVehicle& v = tracked_.at(id);
  if (relation == v.relation) {
    return;
  }
  v.relation = relation;
  apply_parameters(v);
}

void SumoWorld::set_contesting(const std::string& id, bool contesting, double tau_factor) {
  TrackedVehicle& v = tracked_.at(id);
  if (contesting == v.contesting) {
    return;
  }
  v.contesting = contesting;
  contest_tau_factor_ = tau_factor;
  apply_parameters(v);
}

void SumoWorld::apply_parameters(TrackedVehicle& v) {
  const AvResponseProfile& profile = config_.av_response;
  ResponseChange change;  // identity
  if (v.relation == AvRelation::kLeader) {
    change = profile.leader;
  } else if (v.relation == AvRelation::kFollower) {
    change = profile.follower;
  } else if (v.relation == AvRelation::kNeighbour) {
    change = profile.neighbour;
  }
  const double contest_tau = v.contesting ? contest_tau_factor_ : 1.0;
  const double contest_cooperative = v.contesting ? 0.0 : 1.0;
  libsumo::Vehicle::setTau(v.id, v.driver.tau_s * change.tau_factor * contest_tau);
  libsumo::Vehicle::setMinGap(v.id, std::max(0.0, v.base_min_gap_m + change.min_gap_extra_m));
  libsumo::Vehicle::setParameter(v.id, "laneChangeModel.lcAssertive",
                                 format("%.6f", v.driver.lc_assertive * change.lc_assertive_factor));
  libsumo::Vehicle::setParameter(
      v.id, "laneChangeModel.lcCooperative",
      format("%.6f", std::min(1.0, v.driver.lc_cooperative * change.lc_cooperative_factor) * contest_cooperative));
}

void SumoWorld::hold_acceleration(const std::string& id, double accel_mps2, double duration_s) {
  libsumo::Vehicle::setAcceleration(id, accel_mps2, duration_s);
}

void SumoWorld::open_gap(const std::string& id, const std::string& reference, double headway_s, double duration_s) {
  // Space headway 2 m, gap opened at the driver's own rate (change rate 1), its own deceleration.
  libsumo::Vehicle::openGap(id, headway_s, 2.0, duration_s, 1.0, -1.0, reference);
}

void SumoWorld::close_gap(const std::string& id) { libsumo::Vehicle::deactivateGapControl(id); }

void SumoWorld::push_av(const vehicle::State& av) {
  PoseSumo pose = to_sumo({av.x_m, av.y_m, av.yaw_rad}, config_.vehicle.length_m);
  // On a junction shorter than kShortJunction_m (netconvert's junction at a node where the road turns by a
  // degree, as OSM networks have at every node) SUMO maps the moved AV onto no lane, and a step later may abort
  // (MSVehicle::getBackPositionOnLane). Such a front bumper is pushed on to just past the junction, at most 1.1 m
  // along the AV's heading: SUMO's AV is then that much ahead of the plant for a step.
  if (short_junctions_) {
    constexpr double kPastJunction_m = 0.1;
    const libsumo::TraCIRoadPosition at = libsumo::Simulation::convertRoad(pose.front_x_m, pose.front_y_m);
    if (!at.edgeID.empty() && at.edgeID[0] == ':') {
      const double length_m = libsumo::Lane::getLength(at.edgeID + "_" + std::to_string(at.laneIndex));
      if (length_m < kShortJunction_m) {
        const double ahead_m = std::max(0.0, length_m - at.pos) + kPastJunction_m;
        pose.front_x_m += ahead_m * std::cos(av.yaw_rad);
        pose.front_y_m += ahead_m * std::sin(av.yaw_rad);
      }
    }
  }
  libsumo::Vehicle::moveToXY(kEgoId, "", -1, pose.front_x_m, pose.front_y_m, pose.angle_deg, 2);
  libsumo::Vehicle::setSpeed(kEgoId, std::max(0.0, av.vx_mps));
}

void SumoWorld::step() { libsumo::Simulation::step(); }

AvRoadCheck SumoWorld::check_av_on_road(const vehicle::State& av) const {
  AvRoadCheck out;
  out.frenet = road_.reference.to_frenet({av.x_m, av.y_m});
  out.on_road = road_.on_road(out.frenet.s_m, out.frenet.d_m);
  out.mapped_by_sumo = !libsumo::Vehicle::getLaneID(kEgoId).empty() && libsumo::Vehicle::getLaneIndex(kEgoId) >= 0;
  if (out.mapped_by_sumo) {
    const PoseWorld reported = sumo_pose(kEgoId, config_.vehicle.length_m);
    out.pose_error_m = std::hypot(reported.x_m - av.x_m, reported.y_m - av.y_m);
  }
  return out;
}

}  // namespace iaplan::sim
