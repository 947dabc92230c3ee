// Fuzzes the NGSIM reader and the conversion into episode logs (import-ngsim without its file writes), in
// both modes (--mode lane-change, and --mode all split by vehicle), and checks that whatever the importer
// produces, the project's own readers accept: every episode CSV, road.json, manifest.json and split.json parse
// again.
#include "iaplan/common/error.hpp"
#include "iaplan/common/road.hpp"
#include "iaplan/data/episode_csv.hpp"
#include "iaplan/data/ngsim.hpp"
#include "iaplan/data/run_output.hpp"

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<iaplan::data::NgsimRow> rows;
  try {
    rows = iaplan::data::parse_ngsim(text, "fuzz.txt");
  } catch (const iaplan::InputError&) {
    return 0;
  }
  iaplan::data::NgsimImportOptions all;
  all.mode = "all";
  all.split = {0.5, 0.25, 0.25};
  for (const auto& options : {iaplan::data::NgsimImportOptions{}, all}) {
    iaplan::data::NgsimConversion conversion;
    try {
      conversion = iaplan::data::convert_ngsim(rows, "fuzz.txt", "fuzz.txt", "0", options);
    } catch (const iaplan::InputError&) {
      continue;
    }
    // What the importer wrote must read back (an InputError here is a bug of the importer: abort).
    try {
      iaplan::RoadGeometry::from_json(conversion.road_json, "road.json");
      for (const auto& run : conversion.runs) {
        for (const auto& [name, csv] : run.episode_logs) iaplan::data::parse_episode_csv(csv, name);
        iaplan::data::Manifest::parse(run.manifest.to_json(), "manifest.json");
      }
      if (!conversion.split_json.empty()) (void)nlohmann::json::parse(conversion.split_json);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "import-ngsim (mode %s) wrote what its readers reject: %s\n", options.mode.c_str(),
                   e.what());
      std::abort();
    }
  }
  return 0;
}
