// iaplan import-ngsim: NGSIM trajectory file → episode logs (docs/ngsim_import.md).
#include "app/cli_checks.hpp"
#include "app/command_registry.hpp"
#include "iaplan/data/ngsim.hpp"

#include <iostream>
#include <memory>
#include <string>

namespace iaplan::app {
namespace {

struct ImportArgs {
  std::string in;
  std::string out;
  data::NgsimImportOptions options;
};

CommandRegistration reg{
    "import-ngsim", [](CLI::App& app) {
      auto args = std::make_shared<ImportArgs>();
      auto* cmd = app.add_subcommand("import-ngsim", "Convert an NGSIM trajectory file into lane-change episode logs");
      cmd->add_option("--in", args->in, "NGSIM file (whitespace-separated, or CSV with header)")
          ->required()
          ->check(checks::existing_file());
      cmd->add_option("--out", args->out, "Output directory (episodes/, road.json, manifest.json)")
          ->required()
          ->check(checks::output_directory());
      cmd->add_option("--speed-limit", args->options.speed_limit_mps, "Speed limit for road.json [m/s]")
          ->check(checks::number_in(0.1, 100.0, "a speed limit in [0.1, 100] m/s"));
      cmd->callback([args] {
        const auto s = data::import_ngsim(args->in, args->out, args->options);
        std::cerr << "import-ngsim: " << s.rows << " rows, " << s.vehicles << " tracks, " << s.lane_count
                  << " lanes of " << s.lane_width_m << " m, " << s.lane_changes << " lane changes -> " << s.episodes
                  << " episodes (" << s.skipped_no_ego << " without a destination-lane neighbour, " << s.skipped_short
                  << " too short) in " << args->out << "\n";
      });
    }};

}  // namespace
}  // namespace iaplan::app
