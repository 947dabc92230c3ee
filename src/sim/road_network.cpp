#include "sim/road_network.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/sim/episode.hpp"
#include "sim/sumo_session.hpp"

#include <libsumo/libsumo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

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

namespace {

// A lane's right edge: its centre line shifted right by half its width (normal from the neighbouring points),
// shifted further right by `extra_m`.
std::vector<Point2> right_edge(const std::string& lane, double extra_m) {
  const double half = 0.5 * libsumo::Lane::getWidth(lane) + extra_m;
  const auto shape = libsumo::Lane::getShape(lane).value;
  std::vector<Point2> out;
  for (std::size_t i = 0; i < shape.size(); ++i) {
    const auto& a = shape[i == 0 ? 0 : i - 1];
    const auto& b = shape[i + 1 < shape.size() ? i + 1 : i];
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    if (len < 1e-9) {
      continue;
    }
    out.push_back({shape[i].x + half * (b.y - a.y) / len, shape[i].y - half * (b.x - a.x) / len});
  }
  return out;
}

// The lane of `edge` that continues `from` (a lane of the previous edge): among its successors on that edge
// (all lanes of the edge if it has none there), the one whose shape starts nearest to where `from` ends, so
// that the reference line runs on where a lane is added or dropped beside it.
std::string next_chain_lane(const std::string& from, const std::string& edge) {
  std::vector<int> candidates;
  for (const auto& link : libsumo::Lane::getLinks(from)) {
    const std::string& lane = link.approachedLane;
    if (lane.rfind(edge + "_", 0) == 0) {
      candidates.push_back(std::stoi(lane.substr(edge.size() + 1)));
    }
  }
  if (candidates.empty()) {
    for (int i = 0; i < libsumo::Edge::getLaneNumber(edge); ++i) {
      candidates.push_back(i);
    }
  }
  int best = candidates.front();
  const auto end = libsumo::Lane::getShape(from).value.back();
  double nearest = std::numeric_limits<double>::infinity();
  for (const int i : candidates) {
    const auto start = libsumo::Lane::getShape(edge + "_" + std::to_string(i)).value.front();
    const double d = std::hypot(start.x - end.x, start.y - end.y);
    if (d < nearest) {
      nearest = d;
      best = i;
    }
  }
  return edge + "_" + std::to_string(best);
}

// Where the chain lane itself ends (its rightmost lane merging into the next), the next chain lane continues
// another lane of the previous edge: the one whose centre line ends nearest to where the next chain lane starts.
// The reference line then moves right of the next chain lane by that lane's offset from the previous chain lane
// (the widths between them, left positive), so that every lane keeps its offset d across the junction. Measured
// geometrically instead (the offset of the next lane's start along the previous edge's normal), a turn at the
// node added the junction's length times the turn's sine (0.14 m for 2 degrees).
double continued_lane_offset_m(const std::string& previous_chain, const std::string& next_chain) {
  const std::string edge = libsumo::Lane::getEdgeID(previous_chain);
  const int chain = std::stoi(previous_chain.substr(edge.size() + 1));
  const auto start = libsumo::Lane::getShape(next_chain).value.front();
  int nearest = chain;
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < libsumo::Edge::getLaneNumber(edge); ++i) {
    const auto end = libsumo::Lane::getShape(edge + "_" + std::to_string(i)).value.back();
    const double d = std::hypot(start.x - end.x, start.y - end.y);
    if (d < best) {
      best = d;
      nearest = i;
    }
  }
  double offset_m = 0.0;
  for (int i = std::min(chain, nearest); i < std::max(chain, nearest); ++i) {
    offset_m += libsumo::Lane::getWidth(edge + "_" + std::to_string(i));
  }
  return nearest >= chain ? offset_m : -offset_m;
}

// The lanes of `edge` as offsets from the reference line, which runs `shift_m` to the right of the right edge
// of lane `chain` (lanes are parallel within an edge: offsets accumulate the widths).
std::vector<LaneInfo> edge_lanes(const std::string& edge, int chain, double shift_m) {
  const int count = libsumo::Edge::getLaneNumber(edge);
  std::vector<LaneInfo> lanes(static_cast<std::size_t>(count));
  std::vector<double> right(static_cast<std::size_t>(count) + 1, 0.0);  // right edge offset of lane i
  for (int i = 0; i < count; ++i) {
    lanes[i].index = i;
    lanes[i].width_m = libsumo::Lane::getWidth(edge + "_" + std::to_string(i));
    lanes[i].speed_limit_mps = libsumo::Lane::getMaxSpeed(edge + "_" + std::to_string(i));
  }
  for (int i = 0; i < count; ++i) {
    right[i + 1] = right[i] + lanes[i].width_m;
  }
  for (int i = 0; i < count; ++i) {
    lanes[i].centre_d_m = right[i] - right[chain] + 0.5 * lanes[i].width_m + shift_m;
  }
  return lanes;
}

bool same_layout(const std::vector<LaneInfo>& a, const std::vector<LaneInfo>& b) {
  if (a.size() != b.size()) {
    return false;
  }
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::abs(a[i].centre_d_m - b[i].centre_d_m) > 1e-3 || std::abs(a[i].width_m - b[i].width_m) > 1e-3 ||
        std::abs(a[i].speed_limit_mps - b[i].speed_limit_mps) > 1e-3) {
      return false;
    }
  }
  return true;
}

// The edges the road frame follows. A route that starts on a one-lane on-ramp joins a multi-lane road (its
// acceleration lane beside the through lanes): the frame follows that road's own edges upstream of the join
// instead of the ramp's, so that the through lanes, where the HDVs come from, are lanes of the frame before the
// join too (their offsets continue those after it). Upstream edges are taken while they lead into the join's
// through lanes, the one with the most lanes first, up to 1 km. Any other route: its own edges.
std::vector<std::string> frame_edges(const std::vector<std::string>& route) {
  std::size_t join = 0;
  while (join < route.size() && libsumo::Edge::getLaneNumber(route[join]) < 2) {
    ++join;
  }
  if (join == 0 || join == route.size()) {
    return route;
  }
  std::vector<std::string> upstream;
  std::string into = route[join];
  double length_m = 0.0;
  constexpr double kUpstream_m = 1000.0;
  const std::vector<std::string> lanes = libsumo::Lane::getIDList();
  while (length_m < kUpstream_m) {
    std::string best;
    int best_lanes = 0;
    for (const std::string& lane : lanes) {
      const std::string edge = libsumo::Lane::getEdgeID(lane);
      if (edge.empty() || edge[0] == ':' || edge == route[join - 1] ||
          std::find(upstream.begin(), upstream.end(), edge) != upstream.end()) {
        continue;
      }
      for (const auto& link : libsumo::Lane::getLinks(lane)) {
        if (libsumo::Lane::getEdgeID(link.approachedLane) == into && libsumo::Edge::getLaneNumber(edge) > best_lanes) {
          best = edge;
          best_lanes = libsumo::Edge::getLaneNumber(edge);
        }
      }
    }
    if (best.empty()) {
      break;
    }
    upstream.insert(upstream.begin(), best);
    length_m += libsumo::Lane::getLength(best + "_0");
    into = best;
  }
  if (upstream.empty()) {
    return route;
  }
  upstream.insert(upstream.end(), route.begin() + static_cast<std::ptrdiff_t>(join), route.end());
  return upstream;
}

// The largest distance [m] between SUMO's lane centre lines along the route and the same lanes in our road frame
// (their offsets d from the reference line), sampled every 5 m along each lane's shape, with where it is. The
// planner drives our lanes and SUMO its own: where they part, a plan to a lane's centre is a plan beside it.
struct LaneDisagreement {
  double distance_m = 0.0;
  std::string lane;
  Point2 at;
};

LaneDisagreement lane_disagreement(const RoadGeometry& road, const std::vector<std::string>& edges,
                                   const std::vector<std::pair<std::size_t, std::vector<LaneInfo>>>& layouts) {
  constexpr double kSample_m = 5.0;
  LaneDisagreement worst;
  for (std::size_t e = 0; e < edges.size(); ++e) {
    for (const LaneInfo& lane : layouts[e].second) {
      const std::string id = edges[e] + "_" + std::to_string(lane.index);
      const auto shape = libsumo::Lane::getShape(id).value;
      for (std::size_t i = 0; i + 1 < shape.size(); ++i) {
        const double len = std::hypot(shape[i + 1].x - shape[i].x, shape[i + 1].y - shape[i].y);
        const int n = std::max(1, static_cast<int>(std::ceil(len / kSample_m)));
        for (int k = 0; k <= n; ++k) {
          const double f = static_cast<double>(k) / n;
          const Point2 p{shape[i].x + f * (shape[i + 1].x - shape[i].x),
                         shape[i].y + f * (shape[i + 1].y - shape[i].y)};
          const double off = std::abs(road.reference.to_frenet(p).d_m - lane.centre_d_m);
          if (off > worst.distance_m) {
            worst = {off, id, p};
          }
        }
      }
    }
  }
  return worst;
}

}  // namespace

RoadGeometry road_from_network(const std::string& route_id) {
  const auto route = libsumo::Route::getEdges(route_id);
  if (route.empty()) {
    throw InputError("route '" + route_id + "' has no edges");
  }
  const std::vector<std::string> edges = frame_edges(route);
  // The chain of lanes the reference line follows: lane 0 of the first edge, then whatever it connects to.
  // Its right edge is the reference line, continuous even where lanes are added or dropped on the right: where
  // the chain lane itself ends (merging into the lane beside it), the line continues at the same lateral place,
  // shifted right of the next chain lane's edge by the lanes that ended (their offsets grow by as much).
  RoadGeometry road;
  std::vector<Point2> reference;
  std::vector<std::pair<std::size_t, std::vector<LaneInfo>>> layouts;  // (first reference point, lanes)
  std::string chain = edges.front() + "_0";
  double shift_m = 0.0;  // the reference line's offset to the right of the chain lane's right edge
  for (std::size_t e = 0; e < edges.size(); ++e) {
    if (e > 0) {
      const std::string previous = chain;
      chain = next_chain_lane(chain, edges[e]);
      shift_m += continued_lane_offset_m(previous, chain);
    }
    const int chain_index = std::stoi(chain.substr(edges[e].size() + 1));
    const std::size_t first_point = reference.size();
    for (const Point2& p : right_edge(chain, shift_m)) {
      if (!reference.empty() && std::hypot(reference.back().x_m - p.x_m, reference.back().y_m - p.y_m) < 1e-3) {
        continue;
      }
      reference.push_back(p);
    }
    layouts.emplace_back(first_point, edge_lanes(edges[e], chain_index, shift_m));
  }
  if (reference.size() < 2) {
    throw InputError("route '" + route_id + "': lane shape has fewer than two points");
  }
  road.reference = ReferenceLine(reference);
  // 0.3 m: above the sagitta of SUMO's 20 m chords on the shipped curves (0.17 m at R 300 m), below anything
  // a planner's margin absorbs.
  constexpr double kMaxDisagreement_m = 0.3;
  const LaneDisagreement worst = lane_disagreement(road, edges, layouts);
  if (worst.distance_m > kMaxDisagreement_m) {
    char text[400];
    std::snprintf(text, sizeof text,
                  "route '%s': the road frame built from the network puts lane '%s' %.2f m from SUMO's centre line "
                  "at x = %.2f m, y = %.2f m (expected at most %.2f m); the road cannot be planned on",
                  route_id.c_str(), worst.lane.c_str(), worst.distance_m, worst.at.x_m, worst.at.y_m,
                  kMaxDisagreement_m);
    throw InputError(text);
  }
  road.lanes = layouts.front().second;
  const std::vector<LaneInfo>* current = &road.lanes;
  for (std::size_t e = 1; e < layouts.size(); ++e) {
    if (same_layout(*current, layouts[e].second)) {
      continue;
    }
    const std::size_t at = std::min(layouts[e].first, reference.size() - 1);
    RoadSection section;
    section.s_begin_m = road.reference.to_frenet(reference[at]).s_m;
    section.lanes = layouts[e].second;
    // SUMO's junction between the edges: the previous edge's lanes end where it begins, and its shape tapers
    // from their edges to the next edge's (a dropped lane narrows to nothing across it).
    if (at > 0) {
      section.taper_m = std::max(0.0, section.s_begin_m - road.reference.to_frenet(reference[at - 1]).s_m);
    }
    road.sections.push_back(std::move(section));
    current = &road.sections.back().lanes;
  }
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
  SumoSession session(sumo_arguments(config.scenario.sumocfg, config.scenario.step_length_s, 0, 3.0, 1.0, "",
                                     config.driver.car_following_model));
  return libsumo::Route::getEdges(resolve_route(config.scenario.route_id));
}

namespace {

// The encounter's lanes are drawn on the layout where the route begins, so both vehicles must start there.
void check_encounter_layout(const SimConfig& config, const RoadGeometry& road) {
  if (road.sections.empty() || config.encounter.kind == "lane_end") {  // lane_end starts before its lane's end
    return;
  }
  const EncounterConfig& en = config.encounter;
  const double latest_start_m = en.start_s_m.max + std::max(0.0, en.gap_m.max);
  if (road.sections.front().s_begin_m <= latest_start_m) {
    char text[320];
    std::snprintf(text, sizeof text,
                  "scenario '%s': the lane layout changes at s = %.1f m, before the encounter's latest start "
                  "(%.1f m: encounter.start_s_m up to %.1f m plus encounter.gap_m up to %.1f m); expected the "
                  "vehicles to start on the route's first layout",
                  config.scenario.sumocfg.c_str(), road.sections.front().s_begin_m, latest_start_m, en.start_s_m.max,
                  en.gap_m.max);
    throw InputError(text);
  }
}

}  // namespace

RoadGeometry load_road(const SimConfig& config) {
  check_scenario_file(config);
  auto& cache = geometry_cache();
  const std::string key = config.scenario.sumocfg + "#" + config.scenario.route_id;
  if (cache.key == key) {
    check_encounter_layout(config, cache.road);
    return cache.road;
  }
  try {
    SumoSession session(sumo_arguments(config.scenario.sumocfg, config.scenario.step_length_s, 0, 3.0, 1.0, "",
                                       config.driver.car_following_model));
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
  check_encounter_layout(config, cache.road);
  return cache.road;
}

std::string sumo_version() {
  const auto v = libsumo::Simulation::getVersion();
  std::string text = v.second;
  const auto pos = text.rfind(' ');
  return pos == std::string::npos ? text : text.substr(pos + 1);
}

}  // namespace iaplan::sim
