#pragma once
// Helpers shared by the real-SUMO tests of sim/.
#include "iaplan/sim/episode.hpp"

#include <algorithm>
#include <iterator>
#include <string>
#include <vector>

namespace iaplan::sim::test {

/// The logged rows of one vehicle of an episode, in time order.
inline std::vector<VehicleRecord> rows_of(const EpisodeResult& r, const std::string& id) {
  std::vector<VehicleRecord> out;
  std::copy_if(r.rows.begin(), r.rows.end(), std::back_inserter(out),
               [&](const VehicleRecord& v) { return v.vehicle_id == id; });
  return out;
}

}  // namespace iaplan::sim::test
