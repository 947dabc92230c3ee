// Fuzzes the NGSIM reader and the conversion into episode logs (import-ngsim without its file writes), and
// checks that whatever the importer produces, the project's own readers accept: every episode CSV, road.json
// and manifest.json parse again.
#include "iaplan/common/error.hpp"
#include "iaplan/common/road.hpp"
#include "iaplan/data/episode_csv.hpp"
#include "iaplan/data/ngsim.hpp"
#include "iaplan/data/run_output.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  iaplan::data::NgsimConversion conversion;
  try {
    conversion = iaplan::data::convert_ngsim(iaplan::data::parse_ngsim(text, "fuzz.txt"), "fuzz.txt", "fuzz.txt", "0");
  } catch (const iaplan::InputError&) {
    return 0;
  }
  // What the importer wrote must read back (an InputError here is a bug of the importer: abort).
  try {
    for (const auto& [name, csv] : conversion.episode_logs) iaplan::data::parse_episode_csv(csv, name);
    iaplan::RoadGeometry::from_json(conversion.road_json, "road.json");
    iaplan::data::Manifest::parse(conversion.manifest.to_json(), "manifest.json");
  } catch (const iaplan::InputError& e) {
    std::fprintf(stderr, "import-ngsim wrote what its readers reject: %s\n", e.what());
    std::abort();
  }
  return 0;
}
