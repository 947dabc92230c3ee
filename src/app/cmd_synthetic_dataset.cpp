// iaplan synthetic-dataset: a two-vehicle interaction dataset with known dynamics (tests, benchmarks).
#include "app/cli_checks.hpp"
#include "app/command_registry.hpp"
#include "iaplan/predict/dataset.hpp"

#include <iostream>
#include <memory>
#include <string>

namespace iaplan::app {
namespace {

struct SyntheticArgs {
  std::string out;
  predict::SyntheticOptions options;
  unsigned long long seed = 1;
};

CommandRegistration reg{
    "synthetic-dataset", [](CLI::App& app) {
      auto args = std::make_shared<SyntheticArgs>();
      auto* cmd = app.add_subcommand("synthetic-dataset",
                                     "Write a synthetic ego/target dataset in the predictor dataset format");
      cmd->add_option("--out", args->out, "Dataset directory to write")->required()->check(checks::output_directory());
      cmd->add_option("--episodes", args->options.episodes, "Number of episodes")->check(checks::positive_integer());
      cmd->add_option("--duration", args->options.duration_s, "Episode length [s]")
          ->check(checks::number_in(9.0, 600.0, "an episode length in [9, 600] s"));
      cmd->add_option("--stride", args->options.window_stride, "Window stride [0.2 s steps]")
          ->check(checks::positive_integer());
      cmd->add_option("--seed", args->seed, "Seed")->check(checks::unsigned_integer());
      cmd->add_option("--kind", args->options.kind, "Target response: hdv_hdv (teacher data) or av_hdv")
          ->check(checks::one_of({"hdv_hdv", "av_hdv"}));
      cmd->add_flag("--target-leader", args->options.target_leader,
                    "Give the target a leader in its own lane (neighbour slot 0) that it follows until it merges");
      cmd->add_option("--leader-reaction", args->options.leader_reaction_s,
                      "With --target-leader: the target's reaction time to its leader [s] (default 1)")
          ->check(checks::number_in(0.0, 2.0, "a reaction time in [0, 2] s"));
      cmd->callback([args] {
        predict::SyntheticOptions options = args->options;
        options.seed = args->seed;
        const predict::Dataset data = predict::make_synthetic_dataset(options);
        predict::write_dataset(args->out, data, "iaplan synthetic-dataset");
        std::cerr << "synthetic-dataset: " << data.samples() << " samples in " << data.episodes.size()
                  << " episodes -> " << args->out << "\n";
      });
    }};

}  // namespace
}  // namespace iaplan::app
