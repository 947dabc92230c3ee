// Fuzzes the other files of a run directory: the first byte chooses manifest.json (even) or road.json (odd),
// the rest is the text.
#include "iaplan/common/error.hpp"
#include "iaplan/common/road.hpp"
#include "iaplan/data/run_output.hpp"

#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) {
    return 0;
  }
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    if (data[0] % 2 == 0) {
      iaplan::data::Manifest::parse(text, "manifest.json");
    } else {
      const iaplan::RoadGeometry road = iaplan::RoadGeometry::from_json(text, "road.json");
      road.samples(-50.0, 0.0, 0);  // what the dataset builder asks of it
      road.lane_at(road.left_edge_d_m() - 0.1);
    }
  } catch (const iaplan::InputError&) {
  }
  return 0;
}
