// iaplan import-ngsim: NGSIM trajectory file → episode logs (docs/ngsim_import.md).
#include "app/cli_checks.hpp"
#include "app/command_registry.hpp"
#include "iaplan/common/error.hpp"
#include "iaplan/data/ngsim.hpp"

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>

namespace iaplan::app {
namespace {

struct ImportArgs {
  std::string in;
  std::string out;
  std::string split;
  data::NgsimImportOptions options;
};

/// --split through data::parse_split, whose message already names the option: "--split: '0.7,0.2': ...".
CLI::Validator split_check() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        try {
          data::parse_split(value);
        } catch (const InputError& e) {
          const std::string message = e.what();
          const std::string prefix = "--split ";
          return message.rfind(prefix, 0) == 0 ? message.substr(prefix.size()) : message;
        }
        return {};
      },
      "TRAIN,VALIDATION,TEST");
}

/// --neighbour-range: a finite distance >= 0 (CLI11 prefixes the option: "--neighbour-range: -5 is not ...").
CLI::Validator neighbour_range_check() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(value.c_str(), &end);
        if (value.empty() || end != value.c_str() + value.size() || !std::isfinite(v) || v < 0.0) {
          return (value.empty() ? std::string("an empty value") : value) +
                 " is not a distance >= 0 m (0: no neighbour rows)";
        }
        return {};
      },
      ">= 0");
}

CommandRegistration reg{
    "import-ngsim", [](CLI::App& app) {
      auto args = std::make_shared<ImportArgs>();
      auto* cmd = app.add_subcommand("import-ngsim", "Convert an NGSIM trajectory file into episode logs");
      cmd->add_option("--in", args->in, "NGSIM file (whitespace-separated, or CSV with header)")
          ->required()
          ->check(checks::existing_file());
      cmd->add_option("--out", args->out, "Output directory (episodes/, road.json, manifest.json)")
          ->required()
          ->check(checks::output_directory());
      cmd->add_option("--speed-limit", args->options.speed_limit_mps, "Speed limit for road.json [m/s]")
          ->check(checks::number_in(0.1, 100.0, "a speed limit in [0.1, 100] m/s"));
      cmd->add_option("--mode", args->options.mode,
                      "lane-change: one episode per lane change (the destination-lane neighbour as ego); all: every "
                      "vehicle with its most relevant neighbour (the vehicle in the lane it moves towards, else its "
                      "leader, else the nearest in an adjacent lane, else its follower)")
          ->check(checks::one_of({"lane-change", "all"}));
      cmd->add_option("--split", args->split,
                      "TRAIN,VALIDATION,TEST fractions, e.g. 0.7,0.1,0.2: split by vehicle into OUT/train, "
                      "OUT/validation, OUT/test and OUT/split.json")
          ->check(split_check());
      cmd->add_option("--split-seed", args->options.split_seed, "Seed of the vehicle split")
          ->check(checks::unsigned_integer());
      cmd->add_option("--neighbour-range", args->options.neighbour_range_m,
                      "Every other vehicle within this distance of the target along the road gets rows with role BG "
                      "(id v<Vehicle_ID>) at each step; 0: only the ego and the target [m]")
          ->option_text("METRES")
          ->check(neighbour_range_check());
      cmd->callback([args] {
        data::NgsimImportOptions options = args->options;
        if (!args->split.empty()) options.split = data::parse_split(args->split);
        const auto s = data::import_ngsim(args->in, args->out, options);
        std::cerr << "import-ngsim: " << s.rows << " rows, " << s.vehicles << " tracks, " << s.lane_count
                  << " lanes of " << s.lane_width_m << " m, mode " << options.mode << ": ";
        if (options.mode == "all") {
          std::cerr << s.episodes << " episodes (" << s.steps_without_neighbour
                    << " steps without a neighbour within range, " << s.skipped_brief << " neighbour runs under "
                    << options.min_segment_s << " s, " << s.skipped_short << " too short); steps per partner:";
          for (const auto& [relation, steps] : s.steps_by_relation) std::cerr << " " << relation << " " << steps;
        } else {
          std::cerr << s.lane_changes << " lane changes -> " << s.episodes << " episodes (" << s.skipped_no_ego
                    << " without a destination-lane neighbour, " << s.skipped_short << " too short)";
        }
        if (options.neighbour_range_m > 0.0) {
          std::cerr << "; " << s.neighbour_rows << " neighbour rows (within " << options.neighbour_range_m
                    << " m of the target)";
        } else {
          std::cerr << "; no neighbour rows (--neighbour-range 0)";
        }
        std::cerr << " in " << args->out << "\n";
        for (const auto& [part, count] : s.episodes_per_part) {
          std::cerr << "import-ngsim: " << part << ": " << s.vehicles_per_part.at(part) << " vehicles, " << count
                    << " episodes -> " << args->out << "/" << part << "\n";
        }
      });
    }};

}  // namespace
}  // namespace iaplan::app
