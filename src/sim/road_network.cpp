#include "sim/road_network.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/sim/episode.hpp"
#include "sim/sumo_session.hpp"

#include <libsumo/libsumo.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

namespace iaplan::sim {
namespace {

struct GeometryCache {
  std::string key;
  RoadGeometry road;
};
GeometryCache& geometry_cache() {
  static GeometryCache cache;
  return cache;
}

}  // namespace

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

void check_scenario_file(const SimConfig& config) {
  if (config.scenario.sumocfg.empty()) {
    throw InputError("no scenario: set scenario.sumocfg in the config or pass --scenario FILE.sumocfg");
  }
  if (!std::filesystem::exists(config.scenario.sumocfg)) {
    throw InputError("scenario file '" + config.scenario.sumocfg + "' does not exist");
  }
}

std::vector<std::string> route_edges(const SimConfig& config) {
  check_scenario_file(config);
  SumoSession session(sumo_arguments(config.scenario.sumocfg, config.scenario.step_length_s, 0, 3.0, 1.0, ""));
  return libsumo::Route::getEdges(resolve_route(config.scenario.route_id));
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

std::string sumo_version() {
  const auto v = libsumo::Simulation::getVersion();
  std::string text = v.second;
  const auto pos = text.rfind(' ');
  return pos == std::string::npos ? text : text.substr(pos + 1);
}

}  // namespace iaplan::sim
