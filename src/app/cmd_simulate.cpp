// iaplan simulate / generate: one encounter, or a batch of them by worker processes.
#include "iaplan/experiment/episode_runner.hpp"
#include "app/cli_checks.hpp"
#include "app/command_registry.hpp"
#include "iaplan/runs/resume.hpp"
#include "iaplan/common/error.hpp"

#include <cstdio>
#include <memory>

namespace iaplan::app {
namespace {

struct RunArgs {
  std::string config;
  std::string scenario;
  std::string out;
  unsigned long long seed = 0;
  bool seed_given = false;
  int episodes = 1;
  int jobs = 1;
  std::string shard;
  std::string policy;
  int episode = 0;
  bool overwrite = false;
  bool resume = false;
  int max_failed = 0;
  bool quiet = false;
};

experiment::AppConfig config_from(const RunArgs& a) {
  experiment::AppConfig config = experiment::load_app_config(a.config);
  if (!a.scenario.empty()) {
    config.sim.scenario.sumocfg = a.scenario;
  }
  if (a.seed_given) {
    config.sim.seed = a.seed;
  }
  if (!a.policy.empty()) {
    experiment::set_policy(config, a.policy, "--policy");
  }
  return config;
}

void add_common(CLI::App* cmd, RunArgs& a) {
  cmd->add_option("--config", a.config, "YAML config (configs/default.yaml)")
      ->required()
      ->check(checks::existing_file());
  cmd->add_option("--scenario", a.scenario, "SUMO scenario (.sumocfg), overrides scenario.sumocfg")
      ->check(checks::existing_file());
  cmd->add_option("--out", a.out, "output directory")->required()->check(checks::output_directory());
  cmd->add_option_function<unsigned long long>(
         "--seed",
         [&a](const unsigned long long& s) {
           a.seed = s;
           a.seed_given = true;
         },
         "run seed (overrides the config's seed)")
      ->check(checks::unsigned_integer());
  cmd->add_option("--policy", a.policy,
                  "who drives the AV: scripted, pipeline (predictor + TOPSIS + MPC) or sumo_driver "
                  "(overrides the config's policy)");
  cmd->add_flag("--overwrite", a.overwrite, "replace an existing run in --out");
  cmd->add_flag("--quiet", a.quiet, "no progress output");
}

int report(const runs::BatchSummary& s, const std::string& out) {
  std::fprintf(stderr, "[iaplan] done: %d ok, %d failed in %.2f s -> %s/manifest.json\n", s.ok, s.failed, s.wall_s,
               out.c_str());
  return s.ok == 0 && s.failed > 0 ? 1 : 0;
}

/// An interrupted run: what is kept and how to continue (exit 128 + signal).
void exit_if_interrupted(const runs::BatchSummary& s, const std::string& out) {
  if (s.stop_signal != 0) {
    throw ExitWith(128 + s.stop_signal, "interrupted by " + runs::signal_name(s.stop_signal) + ": " +
                                            std::to_string(s.finished) + " of " + std::to_string(s.total) +
                                            " episodes are complete and recorded in " + out +
                                            "/.parts (no manifest yet). " + runs::resume_hint());
  }
}

const CommandRegistration simulate_command{
    "simulate", [](CLI::App& app) {
      auto args = std::make_shared<RunArgs>();
      auto* cmd = app.add_subcommand("simulate", "Run one lane-exchange encounter and log it");
      add_common(cmd, *args);
      cmd->add_option("--episode", args->episode,
                      "episode index to run (default 0): the same encounter as episode N of a generate or "
                      "experiment run with this config and seed");
      cmd->callback([args] {
        if (args->episode < 0) {
          throw InputError("--episode: " + std::to_string(args->episode) + " is not an episode index (0, 1, ...)");
        }
        const experiment::AppConfig config = config_from(*args);
        runs::BatchOptions options;
        options.out_dir = args->out;
        options.episodes = args->episode + 1;
        options.only_episode = args->episode;
        options.jobs = 1;
        options.overwrite = args->overwrite;
        options.progress = false;
        options.command = "simulate";
        const int code = report(experiment::run_episodes(config, options), args->out);
        if (code != 0) {
          throw std::runtime_error("the episode failed; see " + args->out + "/manifest.json for the reason");
        }
      });
    }};

const CommandRegistration generate_command{
    "generate", [](CLI::App& app) {
      auto args = std::make_shared<RunArgs>();
      auto* cmd = app.add_subcommand("generate", "Run a batch of randomised encounters (worker processes, shards)");
      add_common(cmd, *args);
      cmd->add_option("--episodes", args->episodes, "number of episodes")
          ->required()
          ->check(checks::positive_integer());
      cmd->add_option("--jobs", args->jobs, "worker processes")
          ->check(checks::integer_in(1, 256, "a number of worker processes in [1, 256]"));
      cmd->add_option("--shard", args->shard, "run only shard i of N (1-based), e.g. 2/8; merge with 'iaplan merge'");
      cmd->add_flag("--resume", args->resume,
                    "continue the run in --out (interrupted, or finished with failed episodes): keeps the "
                    "episodes whose logs match their checksums, redoes the rest; refuses another run")
          ->excludes("--overwrite");
      cmd->add_option("--max-failed", args->max_failed,
                      "failed episodes allowed before the exit code is 3 (default 0); the run always finishes")
          ->check(checks::integer_in(0, 100000000, "a number of episodes >= 0"));
      cmd->callback([args] {
        runs::BatchOptions options;
        if (!args->shard.empty()) {  // before the config: every command-line error first
          runs::parse_shard(args->shard, options.shard_index, options.shard_count);
        }
        const experiment::AppConfig config = config_from(*args);
        options.out_dir = args->out;
        options.episodes = args->episodes;
        options.jobs = args->jobs;
        options.overwrite = args->overwrite;
        options.resume = args->resume;
        options.progress = !args->quiet;
        const runs::BatchSummary summary = experiment::run_episodes(config, options);
        exit_if_interrupted(summary, args->out);
        if (report(summary, args->out) != 0) {
          throw std::runtime_error("every episode failed; see " + args->out + "/manifest.json for the reasons");
        }
        if (summary.failed > args->max_failed) {
          throw ExitWith(3, std::to_string(summary.failed) + " episode(s) failed, more than --max-failed " +
                                std::to_string(args->max_failed) + "; see " + args->out +
                                "/manifest.json for the reasons (--max-failed N allows N; the same command with "
                                "--resume redoes them)");
        }
      });
    }};

}  // namespace
}  // namespace iaplan::app
