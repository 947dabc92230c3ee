#pragma once
// The scenario's road as our RoadGeometry, read from the SUMO network along the route (private to sim/).

#include "iaplan/common/road.hpp"
#include "iaplan/sim/sim_config.hpp"

#include <string>
#include <vector>

namespace iaplan::sim {

/// `wanted` if the loaded scenario defines that route, else its first route. Throws InputError when the
/// scenario defines no route. Needs a loaded simulation.
std::string resolve_route(const std::string& wanted);

/// The road along `route_id` of the loaded simulation: the reference line is the right edge of lane 0, the
/// lanes are offsets from it. Throws InputError for a route without edges or lane shapes.
RoadGeometry road_from_network(const std::string& route_id);

/// The edge ids of the scenario's route (loads SUMO once).
std::vector<std::string> route_edges(const SimConfig& config);

/// Throws InputError when the config names no scenario or the file does not exist.
void check_scenario_file(const SimConfig& config);

}  // namespace iaplan::sim
