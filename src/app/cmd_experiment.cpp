// iaplan experiment: paired closed-loop experiments over variants (iaplan/experiment/experiment.hpp).
#include "iaplan/runs/batch.hpp"
#include "app/cli_checks.hpp"
#include "app/command_registry.hpp"
#include "iaplan/experiment/experiment.hpp"
#include "iaplan/experiment/experiment_config.hpp"
#include "iaplan/runs/resume.hpp"
#include "iaplan/common/error.hpp"

#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

namespace iaplan::app {
namespace {

struct ExperimentArgs {
  std::string config;
  std::string out;
  std::string scenario;
  std::string roads;
  std::string shard;
  std::string variants;
  unsigned long long seed = 0;
  bool seed_given = false;
  int episodes = 0;
  int jobs = 1;
  bool overwrite = false;
  bool resume = false;
  int max_failed = 0;
  bool quiet = false;
};

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) {
      out.push_back(item);
    }
  }
  return out;
}

const CommandRegistration experiment_command{
    "experiment", [](CLI::App& app) {
      auto args = std::make_shared<ExperimentArgs>();
      auto* cmd = app.add_subcommand(
          "experiment",
          "Paired closed-loop experiment: every encounter under every variant with the same seed; writes "
          "runs/, metrics.csv and summary.md");
      cmd->add_option("--config", args->config, "YAML config (configs/default.yaml)")->required();
      cmd->add_option("--episodes", args->episodes, "number of encounters")->required();
      cmd->add_option("--out", args->out, "output directory")->required()->check(checks::output_directory());
      cmd->add_option_function<unsigned long long>(
          "--seed",
          [args](const unsigned long long& s) {
            args->seed = s;
            args->seed_given = true;
          },
          "run seed (overrides the config's seed)");
      cmd->add_option("--jobs", args->jobs, "worker processes");
      cmd->add_option("--shard", args->shard, "run only shard i of N (1-based); merge with 'iaplan merge'");
      auto* scenario =
          cmd->add_option("--scenario", args->scenario, "run every encounter on this SUMO scenario (.sumocfg)");
      cmd->add_option("--roads", args->roads,
                      "run on a road set (e.g. sumo_scenarios/roads/heldout.json; docs/roads.md): episode i on its "
                      "(i mod n)-th road, tables per road and pooled")
          ->excludes(scenario);
      cmd->add_option("--variants", args->variants,
                      "comma-separated variants (default: experiment.variants), e.g. "
                      "with_uncertainty,without_uncertainty,cv_predictor,no_plan_input,sumo_driver");
      cmd->add_flag("--overwrite", args->overwrite, "replace an existing experiment in --out");
      cmd->add_flag("--resume", args->resume,
                    "continue the experiment in --out (interrupted, or finished with failed runs): keeps the runs "
                    "whose logs match their checksums, redoes the rest; refuses another experiment")
          ->excludes("--overwrite");
      cmd->add_option("--max-failed", args->max_failed,
                      "failed runs allowed before the exit code is 3 (default 0); the experiment always finishes");
      cmd->add_flag("--quiet", args->quiet, "no progress output");
      cmd->callback([args] {
        if (args->episodes < 1) {
          throw InputError("--episodes: " + std::to_string(args->episodes) + " is not a positive number of encounters");
        }
        if (args->jobs < 1 || args->jobs > 256) {
          throw InputError("--jobs: " + std::to_string(args->jobs) + " is not in 1..256");
        }
        experiment::AppConfig config = experiment::load_app_config(args->config);
        if (args->seed_given) {
          config.sim.seed = args->seed;
        }
        if (!args->roads.empty()) {
          config.experiment.scenarios = experiment::load_road_set(args->roads);
        }
        if (!args->scenario.empty() && !std::filesystem::exists(args->scenario)) {
          throw InputError("--scenario: file '" + args->scenario + "' does not exist");
        }
        experiment::ExperimentOptions options;
        options.out_dir = args->out;
        options.episodes = args->episodes;
        options.jobs = args->jobs;
        if (args->max_failed < 0) {
          throw InputError("--max-failed: " + std::to_string(args->max_failed) + " is not a number of runs >= 0");
        }
        options.overwrite = args->overwrite;
        options.resume = args->resume;
        options.progress = !args->quiet;
        options.scenario = args->scenario;
        options.variants = split_list(args->variants);
        if (!args->shard.empty()) {
          runs::parse_shard(args->shard, options.shard_index, options.shard_count);
        }
        const experiment::ExperimentSummary s = experiment::run_experiment(config, options);
        if (s.stop_signal != 0) {
          throw ExitWith(128 + s.stop_signal, "interrupted by " + runs::signal_name(s.stop_signal) + ": " +
                                                  std::to_string(s.finished) + " of " + std::to_string(s.total) +
                                                  " runs are complete and recorded under " + args->out +
                                                  "/runs (no tables yet). " + runs::resume_hint());
        }
        std::cout << s.summary_markdown;
        std::fprintf(stderr, "[iaplan] experiment: %d runs ok, %d failed in %.1f s -> %s/summary.md\n", s.ok, s.failed,
                     s.wall_s, args->out.c_str());
        if (s.ok == 0) {
          throw std::runtime_error("every run failed; see " + args->out + "/runs/*/*/manifest.json for the reasons");
        }
        if (s.failed > args->max_failed) {
          throw ExitWith(3, std::to_string(s.failed) + " run(s) failed, more than --max-failed " +
                                std::to_string(args->max_failed) + "; see " + args->out +
                                "/runs/*/*/manifest.json for the reasons (--max-failed N allows N; the same command "
                                "with --resume redoes them)");
        }
      });
    }};

}  // namespace
}  // namespace iaplan::app
