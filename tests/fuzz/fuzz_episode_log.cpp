// Fuzzes the episode-log CSV reader and the dataset builder's sliding windows over what it parsed (the part
// of `iaplan dataset` that reads no files), on a fixed straight two-lane road.
#include "iaplan/common/error.hpp"
#include "iaplan/common/road.hpp"
#include "iaplan/data/dataset.hpp"
#include "iaplan/data/episode_csv.hpp"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace {
const iaplan::RoadGeometry& road() {
  static const iaplan::RoadGeometry r = [] {
    iaplan::RoadGeometry g;
    g.reference = iaplan::ReferenceLine({{0.0, 0.0}, {2000.0, 0.0}});
    g.lanes = {{0, 3.5, 1.75, 30.0}, {1, 3.5, 5.25, 30.0}};
    return g;
  }();
  return r;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto rows = iaplan::data::parse_episode_csv(text, "fuzz.csv");
    std::vector<float> records;
    iaplan::data::append_episode_windows(rows, road(), iaplan::data::DatasetOptions{}, 0, "fuzz.csv", records);
  } catch (const iaplan::InputError&) {
  }
  return 0;
}
