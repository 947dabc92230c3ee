// iaplan merge / dataset: shard outputs into one run; episode logs into a predictor dataset.
#include "app/cli_checks.hpp"
#include "app/command_registry.hpp"
#include "iaplan/experiment/experiment.hpp"
#include "iaplan/data/dataset.hpp"
#include "iaplan/data/run_output.hpp"

#include <cstdio>
#include <memory>

namespace iaplan::app {
namespace {

struct MergeArgs {
  std::string out;
  std::vector<std::string> inputs;
};

const CommandRegistration merge_command{
    "merge", [](CLI::App& app) {
      auto args = std::make_shared<MergeArgs>();
      auto* cmd = app.add_subcommand(
          "merge", "Merge shard outputs of 'iaplan generate --shard' or 'iaplan experiment --shard' into one run");
      cmd->add_option("--out", args->out, "output directory")->required()->check(checks::output_directory());
      cmd->add_option("inputs", args->inputs, "shard output directories")
          ->required()
          ->check(checks::existing_directory());
      cmd->callback([args] {
        std::vector<std::filesystem::path> inputs(args->inputs.begin(), args->inputs.end());
        if (experiment::is_experiment_dir(inputs.front())) {
          experiment::merge_experiments(inputs, args->out);
        } else {
          data::merge_runs(inputs, args->out);
        }
        std::fprintf(stderr, "[iaplan] merged %zu shard(s) -> %s/manifest.json\n", inputs.size(), args->out.c_str());
      });
    }};

struct DatasetArgs {
  std::vector<std::string> logs;
  std::vector<std::string> where;
  std::string out;
  data::DatasetOptions options;
};

const CommandRegistration dataset_command{
    "dataset", [](CLI::App& app) {
      auto args = std::make_shared<DatasetArgs>();
      auto* cmd = app.add_subcommand("dataset", "Build a sliding-window predictor dataset from episode logs");
      cmd->add_option("--logs", args->logs,
                      "run directory of 'simulate'/'generate'/'import-ngsim'; repeat it to pool several runs "
                      "(e.g. one per speed class)")
          ->required()
          ->check(checks::existing_directory());
      cmd->add_option("--out", args->out, "dataset directory (meta.json, samples.f32)")
          ->required()
          ->check(checks::output_directory());
      cmd->add_option("--stride-s", args->options.stride_s, "time between windows [s]")
          ->check(checks::number_in(0.1, 60.0, "a time in [0.1, 60] s"));
      cmd->add_flag("--include-failed", args->options.include_failed, "also use failed episodes");
      cmd->add_option("--where", args->where,
                      "KEY=VALUE: only the episodes whose manifest summary has this value (repeatable, all must "
                      "hold), e.g. --where relation=leader on import-ngsim --mode all, --where kind=cut_in");
      cmd->callback([args] {
        for (const auto& w : args->where) args->options.where.push_back(data::parse_where(w, "--where"));
        const std::vector<std::filesystem::path> runs(args->logs.begin(), args->logs.end());
        const auto stats = data::build_dataset(runs, args->out, args->options);
        std::fprintf(
            stderr, "[iaplan] dataset: %lld samples from %d episodes (%d skipped, %d not matching --where) -> %s\n",
            stats.samples, stats.episodes_used, stats.episodes_skipped, stats.episodes_filtered, args->out.c_str());
      });
    }};

}  // namespace
}  // namespace iaplan::app
